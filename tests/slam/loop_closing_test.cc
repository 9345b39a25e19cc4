// Loop closing on a rendered flight that comes back to its start: a circle and a bit, with
// altitude and attitude telemetry (metric world). With loop closing the final trajectory's
// rigidly aligned ATE must drop against the same run without it; sync mode is deterministic.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cstdio>
#include <cstdlib>
#include <map>

#include "evp/render/flight_path.h"
#include "evp/slam/system/slam.h"
#include "ate_util.h"
#include "rendered_flight.h"

namespace evp::slam {
namespace {

// A circle of radius 10 m at 12 m over procedural ground, 1.2 laps at 3 m/s, 10 Hz.
test::RenderedFlight MakeCircleFlight() {
  render::GroundOptions g;
  g.metres_per_px = 0.02;
  g.procedural.size_px = 3072;
  g.procedural.seed = 7;
  // No crop rows: their 0.75 m period can alias the loop transform by one row period (a known
  // limitation, see loop/loop_closer.h).
  g.procedural.row_contrast = 0.0;
  render::RenderOptions ro;
  ro.camera = render::CameraIntrinsics();
  ro.noise_sigma = 1.5;
  ro.motion_blur = false;
  ro.seed = 7;
  render::FlightPathOptions p;
  p.type = "circle";
  p.altitude_m = 12.0;
  p.speed_m_s = 3.0;
  p.hover_s = 0.5;
  p.circle.radius_m = 10.0;
  p.circle.laps = 1.2;
  p.seed = 7;
  const render::FlightPath path(p);
  return test::RenderedFlight::Render(g, ro, static_cast<int>(path.duration_s() / 0.1),
                                      [&](double t) { return path.At(t).world_from_body; });
}

struct LoopRun {
  double ate_m = 0;
  int tracked = 0;
  int64_t closures = 0, detected = 0, rejected = 0, resets = 0, implausible = 0;
  std::vector<double> loop_ms;
  std::vector<double> loop_scales;  ///< scale of each closed loop's transform
  double metres_per_unit = 1.0;     ///< vision only: the Sim(3) alignment's scale
  std::vector<Eigen::Vector3d> final_positions;
};

// `telemetry` false: vision alone, the map up to scale (the loop is then a Sim(3)); the ATE is
// then after a Sim(3) alignment.
LoopRun Fly(const test::RenderedFlight& f, bool loop, const LoopOptions* loop_options = nullptr,
            bool telemetry = true) {
  SlamOptions o = f.Options();
  if (loop_options) o.loop = *loop_options;
  o.loop.enabled = loop;  // off by default (loop.enabled)
  // Vision-only map (as ORB-SLAM), so that there is drift to correct: with the attitude prior
  // (world.attitude_prior_sigma_deg) the open-loop error of this flight is 0.031 m and the loop
  // takes it to 0.025 m (measured).
  o.world.attitude_prior_sigma_deg = 0;
  Slam slam(o);
  std::map<int64_t, int> frame_of;
  LoopRun out;
  for (std::size_t i = 0; i < f.images.size(); ++i) {
    if (telemetry) {
      EXPECT_TRUE(slam.AddTelemetry(f.TelemetryAt(static_cast<int>(i))));
    }
    const TrackResult r = slam.TrackImage(f.images[i], f.utime_us[i]);
    frame_of[f.utime_us[i]] = static_cast<int>(i);
    out.tracked += r.pose_valid;
    if (std::getenv("EVP_TEST_VERBOSE") && (r.timings.loop_ms > 0 || i % 50 == 0)) {
      std::printf("frame %zu %s kf %d loop %.1f ms closures %ld\n", i, ToString(r.state),
                  r.num_keyframes, r.timings.loop_ms,
                  static_cast<long>(slam.counters().Get("loop.closures")));
    }
  }
  std::vector<Eigen::Vector3d> est, truth;
  for (const auto& e : slam.Trajectory()) {
    est.push_back(e.world_from_camera.translation());
    truth.push_back(f.world_from_camera[frame_of.at(e.utime_us)].translation());
  }
  out.final_positions = est;
  out.ate_m = est.size() < 3 ? 1e9
              : telemetry    ? test::AteSe3(est, truth).rmse_m
                             : test::AteSim3(est, truth).rmse_m;
  if (!telemetry && est.size() >= 3) out.metres_per_unit = test::AteSim3(est, truth).scale;
  out.loop_scales = slam.LoopScales();
  out.closures = slam.counters().Get("loop.closures");
  out.detected = slam.counters().Get("loop.detected");
  out.rejected = slam.counters().Get("loop.rejected");
  out.implausible = slam.counters().Get("loop.rejected.implausible_correction");
  out.resets = slam.counters().Get("resets");
  out.loop_ms = slam.LoopDurationsMs();
  if (std::getenv("EVP_TEST_VERBOSE")) {
    for (const auto& [name, n] : slam.counters().Snapshot()) {
      if (name.rfind("loop.", 0) == 0) std::printf("  %s = %ld\n", name.c_str(), static_cast<long>(n));
    }
  }
  return out;
}

class LoopClosingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { flight_ = new test::RenderedFlight(MakeCircleFlight()); }
  static void TearDownTestSuite() {
    delete flight_;
    delete on_;
  }
  // The run with loop closing, made once for both tests.
  static const LoopRun& On() {
    if (!on_) on_ = new LoopRun(Fly(*flight_, true));
    return *on_;
  }
  static test::RenderedFlight* flight_;
  static LoopRun* on_;
};
test::RenderedFlight* LoopClosingTest::flight_ = nullptr;
LoopRun* LoopClosingTest::on_ = nullptr;

TEST_F(LoopClosingTest, ClosingTheCircleReducesTheError) {
  const int n = static_cast<int>(flight_->images.size());
  const LoopRun off = Fly(*flight_, false);
  const LoopRun& on = On();
  std::printf("%d frames; loop closing off: ATE %.3f m, %d tracked; on: ATE %.3f m, %d tracked, "
              "%ld closed / %ld detected / %ld rejected, loop %.1f ms\n",
              n, off.ate_m, off.tracked, on.ate_m, on.tracked, static_cast<long>(on.closures),
              static_cast<long>(on.detected), static_cast<long>(on.rejected),
              on.loop_ms.empty() ? 0.0 : on.loop_ms.front());
  EXPECT_EQ(off.closures, 0);
  EXPECT_EQ(off.resets, 0);
  EXPECT_EQ(on.resets, 0);
  EXPECT_GE(on.closures, 1);
  EXPECT_GE(on.tracked, n * 9 / 10);
  EXPECT_LT(on.ate_m, 0.8 * off.ate_m);
}

TEST_F(LoopClosingTest, SyncModeIsDeterministic) {
  const LoopRun& a = On();
  const LoopRun b = Fly(*flight_, true);
  EXPECT_EQ(a.closures, b.closures);
  ASSERT_EQ(a.final_positions.size(), b.final_positions.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.final_positions.size(); ++i) {
    worst = std::max(worst, (a.final_positions[i] - b.final_positions[i]).norm());
  }
  EXPECT_LT(worst, 1e-6);
}

// Without telemetry the map is up to scale and its scale drifts: the loop is measured as a
// Sim(3) (the current keyframe resected over the loop's points, the scale from depth ratios,
// loop_resection.h) and the essential graph is a Sim(3) graph (ORB-SLAM2 monocular). Against
// the same run without loop closing, and an SE(3) loop (scale: fixed, what a map without
// telemetry got before). Measured: 0.065 m without, 0.036 m Sim(3), 0.051 m SE(3).
TEST_F(LoopClosingTest, WithoutTelemetryTheLoopIsASim3) {
  const LoopRun off = Fly(*flight_, false, nullptr, false);
  const LoopRun sim3 = Fly(*flight_, true, nullptr, false);
  LoopOptions fixed;
  fixed.scale = "fixed";
  const LoopRun se3 = Fly(*flight_, true, &fixed, false);
  std::printf("vision only, ATE after Sim(3) alignment: no loop closing %.3f m; Sim(3) loop %.3f m "
              "(%ld closed, scale %.4f); SE(3) loop %.3f m (%ld closed)\n",
              off.ate_m, sim3.ate_m, static_cast<long>(sim3.closures),
              sim3.loop_scales.empty() ? 0.0 : sim3.loop_scales.front(), se3.ate_m,
              static_cast<long>(se3.closures));
  std::printf("map units: %.3f m per unit (no loop closing)\n", off.metres_per_unit);
  EXPECT_EQ(off.closures, 0);
  EXPECT_EQ(sim3.resets, 0);
  ASSERT_GE(sim3.closures, 1);
  ASSERT_FALSE(sim3.loop_scales.empty());
  EXPECT_NE(sim3.loop_scales.front(), 1.0);  // the scale was estimated
  for (double s : se3.loop_scales) EXPECT_EQ(s, 1.0);
  EXPECT_LT(sim3.ate_m, 0.8 * off.ate_m);
  EXPECT_LT(sim3.ate_m, se3.ate_m);
}

TEST_F(LoopClosingTest, ACorrectionLargerThanTheDriftBoundIsRejected) {
  // The loop above moves its keyframe about 0.12 m after some 75 m of path; with a bound of
  // 0.02 m + 0.05 % of the path (0.06 m) that is implausible, and no loop is closed.
  LoopOptions tight;
  tight.max_correction_m = 0.02;
  tight.max_correction_path_fraction = 0.0005;
  const LoopRun r = Fly(*flight_, true, &tight);
  std::printf("tight bound: %ld closed, %ld detected, %ld rejected as implausible\n",
              static_cast<long>(r.closures), static_cast<long>(r.detected),
              static_cast<long>(r.implausible));
  EXPECT_GE(On().closures, 1);
  EXPECT_EQ(r.closures, 0);
  EXPECT_GE(r.implausible, 1);
  EXPECT_EQ(r.resets, 0);
}

}  // namespace
}  // namespace evp::slam
