// Closed-loop tests of the controller and the path following: hover, position step, lawnmower
// cross-track, circle. Each test prints its measured figure.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "evp/flight/flight_sim.h"
#include "flight_test_util.h"

namespace evp::flight {
namespace {

using ftest::CalmTruthOptions;
using ftest::Cmd;
using ftest::Configure;
using ftest::DistanceToPolyline;
using ftest::RunFor;
using ftest::RunUntil;
using ftest::TruePoseFeed;

Reference At(double x, double y, double z) {
  Reference r;
  r.position_m = Eigen::Vector3d(x, y, z);
  return r;
}

/// Max 3-D position error over `seconds` of holding `ref`, after `settle_s`.
double HoverError(FlightSim* sim, const Reference& ref, double settle_s, double seconds,
                  const std::function<void()>& each = nullptr) {
  sim->OverrideReference(ref);
  RunFor(sim, settle_s, each);
  double worst = 0;
  RunFor(sim, seconds, [&] {
    if (each) each();
    worst = std::max(worst, (sim->truth().position_m - ref.position_m).norm());
  });
  return worst;
}

TEST(Controller, HoverHoldsPositionWithin5cmInCalmAir) {
  FlightSim sim(CalmTruthOptions(21));
  const double err = HoverError(&sim, At(1, -2, 5), 15, 20);
  std::printf("hover (true-state feedback): max position error %.4f m\n", err);
  RecordProperty("hover_error_m", std::to_string(err));
  EXPECT_LT(err, 0.05);
  EXPECT_GT(sim.truth().position_m.z(), 4.9);  // it did take off
}

TEST(Controller, HoverOnDelayedNoisyVisualPosesWithin5cm) {
  FlightOptions o;
  o.seed = 22;
  o.sensors.gps.denied = true;
  FlightSim sim(o);
  TruePoseFeed feed(&sim, 30, 0.08, 0.01, 99);
  ASSERT_TRUE(sim.HandleCommand(Cmd(1, kCmdEnableEstimation))->accepted);
  RunFor(&sim, 1.0, [&] { feed.Tick(); });
  const double err = HoverError(&sim, At(0, 0, 4), 15, 20, [&] { feed.Tick(); });
  std::printf("hover (estimated, poses 30 Hz, 80 ms latency, 1 cm noise): max error %.4f m\n", err);
  EXPECT_EQ(sim.source(), PositionSource::kVision);
  EXPECT_LT(err, 0.05);
}

/// Overshoot (fraction of the step) of a position step along `axis`.
double StepOvershoot(int axis, double step_m, double* settle_s) {
  FlightSim sim(CalmTruthOptions(23));
  Reference ref = At(0, 0, 5);
  sim.OverrideReference(ref);
  RunFor(&sim, 10);
  const double start = sim.truth().position_m(axis);
  ref.position_m(axis) += step_m;
  sim.OverrideReference(ref);
  double peak = 0;
  double last_outside = 0;
  const double t0 = sim.elapsed_s();
  RunFor(&sim, 15, [&] {
    const double moved = (sim.truth().position_m(axis) - start) / step_m;
    peak = std::max(peak, moved);
    if (std::abs(moved - 1.0) > 0.05) last_outside = sim.elapsed_s() - t0;
  });
  *settle_s = last_outside;
  return peak - 1.0;
}

TEST(Controller, HorizontalStepOvershootBelow10Percent) {
  double settle = 0;
  const double os = StepOvershoot(0, 2.0, &settle);
  std::printf("2 m step in x: overshoot %.1f %%, 5 %% settling %.2f s\n", 100 * os, settle);
  EXPECT_LE(os, 0.10);
  EXPECT_LT(settle, 6.0);
}

TEST(Controller, VerticalStepOvershootBelow10Percent) {
  double settle = 0;
  const double os = StepOvershoot(2, 2.0, &settle);
  std::printf("2 m step in z: overshoot %.1f %%, 5 %% settling %.2f s\n", 100 * os, settle);
  EXPECT_LE(os, 0.10);
  EXPECT_LT(settle, 6.0);
}

TEST(Controller, LawnmowerFollowedWithin30cmCrossTrack) {
  FlightOptions o = CalmTruthOptions(24);
  o.wind.mean_m_s = {1.5, -0.5, 0};  // a light breeze with gusts
  o.wind.gust_sigma_m_s = 0.5;
  FlightSim sim(o);
  MissionSpec m;
  m.pattern = "lawnmower";
  m.altitude_m = 10;
  m.field_length_m = 30;
  m.field_width_m = 20;
  m.row_spacing_m = 5;
  m.speed_m_s = 3;
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, m))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  std::vector<Eigen::Vector3d> path;
  for (int r = 0; r <= 4; ++r) {
    const double y = 5.0 * r;
    path.emplace_back(r % 2 == 0 ? 0 : 30, y, 10);
    path.emplace_back(r % 2 == 0 ? 30 : 0, y, 10);
  }
  double worst = 0, sum = 0;
  int n = 0;
  const double t = RunUntil(&sim, 300, [&] { return sim.state() == MissionState::kLanded; }, [&] {
    if (sim.state() != MissionState::kFlying) return;
    const double d = DistanceToPolyline(sim.truth().position_m, path);
    worst = std::max(worst, d);
    sum += d;
    ++n;
  });
  std::printf("lawnmower 30x20 m, 5 m rows, 3 m/s, wind 1.6 m/s + 0.5 m/s gusts: cross-track max "
              "%.3f m, mean %.3f m, mission %.0f s\n", worst, sum / std::max(n, 1), t);
  RecordProperty("lawnmower_cross_track_max_m", std::to_string(worst));
  EXPECT_GT(n, 1000);
  EXPECT_LT(worst, 0.3);
  EXPECT_EQ(sim.state(), MissionState::kLanded);
  EXPECT_LT(sim.truth().position_m.head<2>().norm(), 0.3);  // returned home
}

TEST(Controller, CircleOfRadius2p2m) {
  FlightSim sim(CalmTruthOptions(25));
  MissionSpec m;
  m.pattern = "circle";
  m.altitude_m = 3;
  m.circle_radius_m = 2.2;
  m.circle_laps = 2;
  m.speed_m_s = 1.0;
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, m))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  double worst_radial = 0, swept = 0, last_angle = 0;
  bool on_circle = false;
  RunUntil(&sim, 200, [&] { return sim.state() == MissionState::kLanded; }, [&] {
    if (sim.state() != MissionState::kFlying) return;
    const Eigen::Vector3d p = sim.truth().position_m;
    const double r = p.head<2>().norm();
    // On the circle once the reference is (the entry line ends at radius 2.2 m).
    const Reference& ref = sim.reference();
    if (!on_circle && std::abs(ref.position_m.head<2>().norm() - 2.2) < 1e-6 &&
        ref.velocity_m_s.norm() > 0.01) {
      on_circle = true;
      last_angle = std::atan2(p.y(), p.x());
    }
    if (!on_circle) return;
    worst_radial = std::max(worst_radial, std::abs(r - 2.2));
    const double a = std::atan2(p.y(), p.x());
    swept += std::remainder(a - last_angle, 2 * M_PI);
    last_angle = a;
  });
  std::printf("circle r=2.2 m, 1 m/s, 2 laps: max radial error %.3f m, swept %.2f laps\n",
              worst_radial, swept / (2 * M_PI));
  EXPECT_LT(worst_radial, 0.1);
  EXPECT_NEAR(swept / (2 * M_PI), 2.0, 0.05);
  EXPECT_EQ(sim.state(), MissionState::kLanded);
}

}  // namespace
}  // namespace evp::flight
