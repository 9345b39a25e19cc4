// Position-source and failsafe tests: flying on the visual pose (GPS denied), the estimate
// stopping -> hover then land, non-metric poses, GPS loss, pose rejection reasons.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "evp/flight/flight_sim.h"
#include "flight_test_util.h"

namespace evp::flight {
namespace {

using ftest::Cmd;
using ftest::Configure;
using ftest::RunFor;
using ftest::RunUntil;
using ftest::TruePoseFeed;

MissionSpec Lawnmower() {
  MissionSpec m;
  m.pattern = "lawnmower";
  m.altitude_m = 6;
  m.field_length_m = 20;
  m.field_width_m = 10;
  m.row_spacing_m = 5;
  m.speed_m_s = 2;
  m.estimate_timeout_s = 1.0;
  return m;
}

/// GPS for take-off, then denied; estimation enabled before start.
FlightOptions GpsDeniedAfter(double seconds, int64_t seed) {
  FlightOptions o;
  o.seed = seed;
  o.sensors.gps.denied_from_s = seconds;
  o.failsafe.hover_s = 4.0;
  return o;
}

/// Settles 0.5 s on the ground, then configures the lawnmower, enables estimation and starts
/// (command ids 1-3), calling `tick` (the pose feed) at every step.
void StartLawnmowerOnVision(FlightSim* sim, const std::function<void()>& tick) {
  RunFor(sim, 0.5, tick);
  ASSERT_TRUE(sim->HandleCommand(Configure(1, Lawnmower()))->accepted);
  ASSERT_TRUE(sim->HandleCommand(Cmd(2, kCmdEnableEstimation))->accepted);
  ASSERT_TRUE(sim->HandleCommand(Cmd(3, kCmdStart))->accepted);
}

TEST(Failsafe, FliesOnTheVisualPoseWithGpsDenied) {
  FlightSim sim(GpsDeniedAfter(5.0, 41));
  TruePoseFeed feed(&sim, 30, 0.08, 0.02, 7);
  auto tick = [&] { feed.Tick(); };
  ASSERT_NO_FATAL_FAILURE(StartLawnmowerOnVision(&sim, tick));
  double worst = 0;
  RunUntil(&sim, 200, [&] { return sim.state() == MissionState::kLanded; }, [&] {
    tick();
    if (sim.state() == MissionState::kFlying) {
      EXPECT_EQ(sim.source(), PositionSource::kVision);
      worst = std::max(worst, (sim.truth().position_m - sim.reference().position_m).norm());
    }
  });
  std::printf("lawnmower on visual poses (GPS denied): max tracking error %.3f m\n", worst);
  EXPECT_EQ(sim.state(), MissionState::kLanded);
  EXPECT_LT(worst, 0.3);
  EXPECT_LT(sim.truth().position_m.head<2>().norm(), 0.3);
  EXPECT_EQ(sim.sensors().gps().fix, GpsFix::kDenied);
  EXPECT_GT(sim.poses_received(), 1000);
  EXPECT_EQ(sim.poses_rejected(), 0);
}

TEST(Failsafe, EstimateStopsThenHoverThenLand) {
  FlightSim sim(GpsDeniedAfter(5.0, 42));
  TruePoseFeed feed(&sim, 30, 0.08, 0.02, 8);
  auto tick = [&] { feed.Tick(); };
  ASSERT_NO_FATAL_FAILURE(StartLawnmowerOnVision(&sim, tick));
  RunFor(&sim, 20, tick);
  ASSERT_EQ(sim.state(), MissionState::kFlying);
  ASSERT_EQ(sim.source(), PositionSource::kVision);
  // The SLAM stops.
  feed.enabled = false;
  const double stop_s = sim.elapsed_s();
  const Eigen::Vector3d at_stop = sim.truth().position_m;
  const double t_fs = RunUntil(&sim, 5, [&] { return sim.state() == MissionState::kFailsafe; }, tick);
  ASSERT_EQ(sim.state(), MissionState::kFailsafe);
  std::printf("failsafe %.2f s after the last pose: %s\n", t_fs, sim.failsafe_reason().c_str());
  EXPECT_GT(t_fs, 0.9);  // estimate_timeout_s = 1 s (the last pose was 80 ms old)
  EXPECT_LT(t_fs, 1.2);
  EXPECT_NE(sim.failsafe_reason().find("estimate stale"), std::string::npos);
  EXPECT_EQ(sim.source(), PositionSource::kNone);
  // Hover: height held on baro/range, level; drift bounded.
  double min_z = 1e9, max_z = -1e9;
  RunUntil(&sim, 10, [&] { return sim.state() != MissionState::kFailsafe; }, [&] {
    tick();
    min_z = std::min(min_z, sim.truth().position_m.z());
    max_z = std::max(max_z, sim.truth().position_m.z());
  });
  EXPECT_EQ(sim.state(), MissionState::kLanding);
  EXPECT_NEAR(sim.elapsed_s() - stop_s - t_fs, 4.0, 0.1);  // hover_s
  EXPECT_GT(min_z, 5.5);
  EXPECT_LT(max_z, 6.5);
  // Refused while in failsafe: no position to fly a mission on.
  EXPECT_FALSE(sim.HandleCommand(Cmd(4, kCmdResume))->accepted);
  const double t_land = RunUntil(&sim, 60, [&] { return sim.state() == MissionState::kLanded; }, tick);
  EXPECT_EQ(sim.state(), MissionState::kLanded);
  EXPECT_TRUE(sim.truth().on_ground);
  const double drift = (sim.truth().position_m.head<2>() - at_stop.head<2>()).norm();
  std::printf("failsafe: hover z in [%.2f, %.2f] m, landed %.1f s later, %.2f m from where the "
              "estimate stopped\n", min_z, max_z, t_land, drift);
  EXPECT_LT(drift, 4.0);  // braking distance from 2 m/s plus attitude-only drift in calm air
}

TEST(Failsafe, NonMetricPosesAreRefusedAndLeadToFailsafe) {
  FlightSim sim(GpsDeniedAfter(8.0, 43));
  TruePoseFeed feed(&sim, 30, 0.05, 0.0, 9);
  feed.metric = false;
  auto tick = [&] { feed.Tick(); };
  RunFor(&sim, 0.5, tick);
  EXPECT_EQ(feed.last_verdict, PoseVerdict::kNotMetric);
  const std::optional<CommandAck> ack = sim.HandleCommand(Cmd(1, kCmdEnableEstimation));
  ASSERT_TRUE(ack.has_value());
  EXPECT_FALSE(ack->accepted);
  EXPECT_NE(ack->reason.find("not metric"), std::string::npos) << ack->reason;
  EXPECT_FALSE(sim.estimation_enabled());
  // Metric poses first, estimation on, then the SLAM switches to an up-to-scale frame.
  feed.metric = true;
  RunFor(&sim, 0.5, tick);
  ASSERT_TRUE(sim.HandleCommand(Configure(2, Lawnmower()))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(3, kCmdEnableEstimation))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(4, kCmdStart))->accepted);
  RunFor(&sim, 12, tick);
  ASSERT_EQ(sim.source(), PositionSource::kVision);
  const int64_t rejected = sim.poses_rejected();
  feed.metric = false;
  RunUntil(&sim, 5, [&] { return sim.state() == MissionState::kFailsafe; }, tick);
  EXPECT_EQ(sim.state(), MissionState::kFailsafe);
  EXPECT_NE(sim.failsafe_reason().find("not metric"), std::string::npos) << sim.failsafe_reason();
  EXPECT_GT(sim.poses_rejected(), rejected + 20);
}

TEST(Failsafe, TrackingLostIsNamedInTheReason) {
  FlightSim sim(GpsDeniedAfter(8.0, 44));
  TruePoseFeed feed(&sim, 30, 0.05, 0.0, 10);
  auto tick = [&] { feed.Tick(); };
  ASSERT_NO_FATAL_FAILURE(StartLawnmowerOnVision(&sim, tick));
  RunFor(&sim, 12, tick);
  feed.tracking_state = 2;  // STATE_LOST
  RunUntil(&sim, 5, [&] { return sim.state() == MissionState::kFailsafe; }, tick);
  EXPECT_EQ(sim.state(), MissionState::kFailsafe);
  EXPECT_NE(sim.failsafe_reason().find("tracking lost"), std::string::npos) << sim.failsafe_reason();
}

TEST(Failsafe, RelocalizationRealignsWithoutAJump) {
  FlightSim sim(GpsDeniedAfter(3.0, 45));
  TruePoseFeed feed(&sim, 30, 0.05, 0.0, 11);
  auto tick = [&] { feed.Tick(); };
  ASSERT_NO_FATAL_FAILURE(StartLawnmowerOnVision(&sim, tick));
  RunFor(&sim, 10, tick);
  // A new map: same world frame here, new reset counter -> the frame is re-aligned, the
  // flight continues on vision.
  feed.reset_counter = 1;
  double worst = 0;
  RunFor(&sim, 10, [&] {
    tick();
    worst = std::max(worst, (sim.truth().position_m - sim.reference().position_m).norm());
  });
  EXPECT_EQ(sim.state(), MissionState::kFlying);
  EXPECT_EQ(sim.source(), PositionSource::kVision);
  EXPECT_LT(worst, 0.3);
}

// A wrong map (the SLAM initialised rotated and at half scale: what a bad initialisation at a
// pitch-over looks like): the fixes fail the tilt gate, the drone does not follow them, the
// failsafe names the reason and lands near where the estimate went wrong.
TEST(Failsafe, WrongMapIsRejectedAndTheDroneDoesNotFlyAway) {
  FlightSim sim(GpsDeniedAfter(5.0, 46));
  TruePoseFeed feed(&sim, 30, 0.08, 0.02, 12);
  auto tick = [&] { feed.Tick(); };
  ASSERT_NO_FATAL_FAILURE(StartLawnmowerOnVision(&sim, tick));
  RunFor(&sim, 12, tick);
  ASSERT_EQ(sim.source(), PositionSource::kVision);
  ASSERT_EQ(sim.poses_inconsistent(), 0);
  const Eigen::Vector3d at_switch = sim.truth().position_m;
  const Eigen::AngleAxisd wrong(25.0 * M_PI / 180.0, Eigen::Vector3d::UnitX());
  feed.reset_counter = 7;  // a new map
  feed.distort = [&](VisionPose* p) {
    p->camera_position_m = at_switch + 0.5 * (wrong * (p->camera_position_m - at_switch));
    p->world_from_camera = Eigen::Quaterniond(wrong) * p->world_from_camera;
  };
  const double t_fs = RunUntil(&sim, 5, [&] { return sim.state() == MissionState::kFailsafe; }, tick);
  ASSERT_EQ(sim.state(), MissionState::kFailsafe);
  std::printf("wrong map: failsafe %.2f s after it, %lld poses inconsistent: %s\n", t_fs,
              static_cast<long long>(sim.poses_inconsistent()), sim.failsafe_reason().c_str());
  EXPECT_NE(sim.failsafe_reason().find("inconsistent"), std::string::npos) << sim.failsafe_reason();
  EXPECT_GT(sim.poses_inconsistent(), 20);
  EXPECT_EQ(feed.last_verdict, PoseVerdict::kInconsistent);
  RunUntil(&sim, 60, [&] { return sim.state() == MissionState::kLanded; }, tick);
  EXPECT_EQ(sim.state(), MissionState::kLanded);
  const double away = (sim.truth().position_m.head<2>() - at_switch.head<2>()).norm();
  std::printf("wrong map: landed %.2f m from where the estimate went wrong\n", away);
  EXPECT_LT(away, 6.0);  // braking from 2 m/s, then the failsafe's drift in calm air
}

// A jump within the same map (no reset): further than the horizontal gate from the prediction.
TEST(Failsafe, PositionJumpWithoutAResetIsRejected) {
  FlightSim sim(GpsDeniedAfter(5.0, 47));
  TruePoseFeed feed(&sim, 30, 0.08, 0.02, 13);
  auto tick = [&] { feed.Tick(); };
  ASSERT_NO_FATAL_FAILURE(StartLawnmowerOnVision(&sim, tick));
  RunFor(&sim, 10, tick);
  feed.distort = [](VisionPose* p) { p->camera_position_m.x() += 5.0; };
  RunFor(&sim, 0.5, tick);
  EXPECT_EQ(feed.last_verdict, PoseVerdict::kInconsistent);
  EXPECT_GT(sim.poses_inconsistent(), 5);
  // The jump ends (the SLAM corrected itself) before the estimate timeout: flight goes on.
  feed.distort = nullptr;
  RunFor(&sim, 2, tick);
  EXPECT_EQ(feed.last_verdict, PoseVerdict::kUsed);
  EXPECT_EQ(sim.state(), MissionState::kFlying);
  EXPECT_EQ(sim.source(), PositionSource::kVision);
}

TEST(Failsafe, GpsLossWithoutEstimationHoversThenLands) {
  FlightSim sim(GpsDeniedAfter(15.0, 46));
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  RunUntil(&sim, 20, [&] { return sim.state() == MissionState::kFailsafe; });
  EXPECT_EQ(sim.state(), MissionState::kFailsafe);
  EXPECT_NEAR(sim.elapsed_s(), 15.0 + 2.0, 0.2);  // gps_timeout_s after the last fix
  EXPECT_NE(sim.failsafe_reason().find("GPS lost"), std::string::npos);
  EXPECT_FALSE(sim.HandleCommand(Cmd(3, kCmdDisableEstimation))->accepted);
  EXPECT_FALSE(sim.HandleCommand(Cmd(4, kCmdReturn))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(5, kCmdLand))->accepted);  // land now, skip the hover
  EXPECT_EQ(sim.state(), MissionState::kLanding);
  RunUntil(&sim, 60, [&] { return sim.state() == MissionState::kLanded; });
  EXPECT_EQ(sim.state(), MissionState::kLanded);
}

TEST(Failsafe, MayHoldOnGpsWhenAllowed) {
  FlightOptions o;
  o.seed = 48;
  o.failsafe.allow_gps = true;
  FlightSim sim(o);
  TruePoseFeed feed(&sim, 30, 0.08, 0.02, 12);
  auto tick = [&] { feed.Tick(); };
  ASSERT_NO_FATAL_FAILURE(StartLawnmowerOnVision(&sim, tick));
  RunFor(&sim, 15, tick);
  ASSERT_EQ(sim.source(), PositionSource::kVision);
  feed.enabled = false;
  RunUntil(&sim, 5, [&] { return sim.state() == MissionState::kFailsafe; }, tick);
  ASSERT_EQ(sim.state(), MissionState::kFailsafe);
  RunFor(&sim, 0.1, tick);
  EXPECT_EQ(sim.source(), PositionSource::kGps);
  const Eigen::Vector3d hold = sim.reference().position_m;
  double worst = 0;
  RunUntil(&sim, 10, [&] { return sim.state() != MissionState::kFailsafe; }, [&] {
    worst = std::max(worst, (sim.truth().position_m.head<2>() - hold.head<2>()).norm());
  });
  EXPECT_EQ(sim.state(), MissionState::kLanding);
  EXPECT_LT(worst, 2.5);  // braking from 2 m/s plus GPS error
}

TEST(Failsafe, NoPoseWithinTheAcquireTimeout) {
  FlightOptions o;
  o.seed = 49;
  o.failsafe.acquire_timeout_s = 5;
  FlightSim sim(o);
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdEnableEstimation))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(3, kCmdStart))->accepted);
  RunFor(&sim, 3);
  EXPECT_EQ(sim.state(), MissionState::kTakingOff);
  EXPECT_EQ(sim.source(), PositionSource::kGps);  // waiting for the estimate
  RunUntil(&sim, 5, [&] { return sim.state() == MissionState::kFailsafe; });
  EXPECT_EQ(sim.state(), MissionState::kFailsafe);
  EXPECT_NEAR(sim.elapsed_s(), 0.5 + 5.0, 0.05);
  EXPECT_NE(sim.failsafe_reason().find("no usable metric pose"), std::string::npos);
}

TEST(Failsafe, StaleAndInvalidPosesAreRejected) {
  FlightSim sim(GpsDeniedAfter(100.0, 47));
  RunFor(&sim, 2.0);
  VisionPose p;
  p.utime = sim.utime() - 2000000;  // 2 s old
  p.world_from_camera = BodyFromCameraRotation();
  EXPECT_EQ(sim.AddPose(p), PoseVerdict::kStale);
  p.utime = sim.utime();
  p.camera_position_m.x() = std::nan("");
  EXPECT_EQ(sim.AddPose(p), PoseVerdict::kInvalid);
  p.camera_position_m.x() = 0;
  p.world_from_camera.coeffs() *= 2;  // not a unit quaternion
  EXPECT_EQ(sim.AddPose(p), PoseVerdict::kInvalid);
  p.world_from_camera = BodyFromCameraRotation();
  EXPECT_EQ(sim.AddPose(p), PoseVerdict::kIgnored);  // fine, but estimation is off
  EXPECT_EQ(sim.poses_received(), 4);
  EXPECT_EQ(sim.poses_rejected(), 3);
  EXPECT_NEAR(sim.pose_age_s(), 0.0, 1e-9);
}

}  // namespace
}  // namespace evp::flight
