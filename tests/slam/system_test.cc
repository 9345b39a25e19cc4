// The Slam facade on rendered images of textured flat ground: initialisation, tracking, metric
// scale and gravity alignment from telemetry, sync vs async mapping, reset and reconfigure.
#include "evp/slam/system/slam.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#include "ate_util.h"
#include "rendered_flight.h"

namespace evp::slam {
namespace {

struct RunResult {
  int init_frame = -1;
  int tracked_after_init = 0;
  int frames_after_init = 0;
  std::vector<Eigen::Vector3d> est, truth;
  std::vector<TrackResult> results;
};

RunResult RunFlight(Slam* slam, const test::RenderedFlight& f, bool telemetry) {
  RunResult out;
  for (std::size_t i = 0; i < f.images.size(); ++i) {
    if (telemetry) {
      EXPECT_TRUE(slam->AddTelemetry(f.TelemetryAt(static_cast<int>(i))));
    }
    const TrackResult r = slam->TrackImage(f.images[i], f.utime_us[i]);
    EXPECT_TRUE(r.accepted) << r.reject_reason;
    if (std::getenv("EVP_TEST_VERBOSE")) {
      std::printf("frame %zu mean %.1f diff %.1f kp %d %s %s ms %.1f\n", i, cv::mean(f.images[i])[0],
                  i ? cv::norm(f.images[i], f.images[i - 1], cv::NORM_L1) / f.images[i].total() : 0.0,
                  r.num_keypoints, ToString(r.state), r.method.c_str(), r.timings.total_ms);
    }
    out.results.push_back(r);
    if (r.initialized_now && out.init_frame < 0) out.init_frame = static_cast<int>(i);
    if (out.init_frame >= 0 && static_cast<int>(i) > out.init_frame) {
      ++out.frames_after_init;
      out.tracked_after_init += r.pose_valid;
    }
    if (r.pose_valid) {
      out.est.push_back(r.world_from_camera.translation());
      out.truth.push_back(f.world_from_camera[i].translation());
    }
  }
  return out;
}

class SystemTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { flight_ = new test::RenderedFlight(test::RenderedFlight::Make(70)); }
  static void TearDownTestSuite() { delete flight_; }
  static test::RenderedFlight* flight_;
};
test::RenderedFlight* SystemTest::flight_ = nullptr;

TEST_F(SystemTest, SyncInitializesAndTracksUpToScaleWithoutTelemetry) {
  Slam slam(flight_->Options());
  const RunResult r = RunFlight(&slam, *flight_, false);
  ASSERT_GE(r.init_frame, 0) << "never initialised";
  EXPECT_LE(r.init_frame, 20);
  EXPECT_GE(r.tracked_after_init, 0.95 * r.frames_after_init);
  EXPECT_EQ(r.results.back().frame, WorldFrame::kFirstCameraUpToScale);
  ASSERT_GE(r.est.size(), 20u);
  const auto ate = test::AteSim3(r.est, r.truth);
  const double length = test::PathLength(r.truth);
  // Goal (issue 3): < 1 % of the distance flown. Measured 0.021 m over 10.1 m (0.21 %).
  EXPECT_LT(ate.rmse_m, 0.01 * length) << "ATE " << ate.rmse_m << " m over " << length << " m";
  const auto snap = slam.Snapshot();
  EXPECT_GE(snap->keyframes.size(), 3u);
  EXPECT_GT(snap->points.size(), 100u);
  // The re-expressed trajectory covers the tracked frames.
  EXPECT_EQ(slam.Trajectory().size(), r.est.size() + 1);  // + the initial reference frame
}

TEST_F(SystemTest, TelemetryGivesMetricGravityAlignedWorld) {
  Slam slam(flight_->Options());
  const RunResult r = RunFlight(&slam, *flight_, true);
  ASSERT_GE(r.init_frame, 0);
  EXPECT_EQ(r.results.back().frame, WorldFrame::kWorldMetric);
  // World: ENU, origin at the first keyframe's camera. Compare displacements from it.
  const auto traj = slam.Trajectory();
  ASSERT_GE(traj.size(), 20u);
  int first = -1;
  for (std::size_t i = 0; i < flight_->utime_us.size(); ++i) {
    if (flight_->utime_us[i] == traj.front().utime_us) first = static_cast<int>(i);
  }
  ASSERT_GE(first, 0);
  // Alignment puts the first keyframe at the origin, and scale-drift corrections leave it
  // there (they rescale the map after it, or the whole map about it).
  const Eigen::Vector3d front = traj.front().world_from_camera.translation();
  std::printf("scale corrections %lld, first keyframe %.2e m from the origin\n",
              static_cast<long long>(slam.counters().Get("world.scale_corrections")), front.norm());
  EXPECT_LT(front.norm(), 1e-6);
  const Eigen::Vector3d origin = flight_->world_from_camera[first].translation();
  double max_err = 0, length = 0;
  for (const auto& e : traj) {
    const int i = static_cast<int>((e.utime_us - flight_->utime_us[0]) / 100000);
    const Eigen::Vector3d truth = flight_->world_from_camera[i].translation() - origin;
    max_err = std::max(max_err, (e.world_from_camera.translation() - front - truth).norm());
    length = std::max(length, truth.norm());
    // Camera looks down in a z-up world.
    const Eigen::Vector3d axis = e.world_from_camera.linear().col(2);
    EXPECT_LT(axis.z(), -0.98);
  }
  EXPECT_GT(length, 5.0);
  EXPECT_LT(max_err, 0.05 * length) << "max error " << max_err << " m over " << length << " m";
}

TEST_F(SystemTest, AsyncMappingTracksToo) {
  SlamOptions o = flight_->Options();
  o.threading = "async";
  Slam slam(o);
  const RunResult r = RunFlight(&slam, *flight_, true);
  slam.WaitForMapping();
  ASSERT_GE(r.init_frame, 0);
  EXPECT_GE(r.tracked_after_init, 0.9 * r.frames_after_init);
  const auto ate = test::AteSim3(r.est, r.truth);
  EXPECT_LT(ate.rmse_m, 0.03 * test::PathLength(r.truth));
  // Goal: 640x380, 1000 features, local mapping running: median tracking <= 12 ms. Printed, not
  // asserted: timing is measured by the benchmarks (bench/), a loaded CI machine must not fail.
  std::vector<double> ms, cpu_ms;
  for (const auto& t : r.results) {
    if (t.state != TrackingState::kOk) continue;
    ms.push_back(t.timings.extract_ms + t.timings.track_ms);
    cpu_ms.push_back(t.timings.track_cpu_ms);
  }
  ASSERT_FALSE(ms.empty());
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) < 0) load[0] = -1;
  std::printf("async 640x380 1000 features: tracking wall median %.1f ms p95 %.1f ms, thread CPU "
              "median %.1f ms p95 %.1f ms, over %zu frames, load average %.2f\n",
              ms[ms.size() / 2], ms[ms.size() * 95 / 100], cpu_ms[cpu_ms.size() / 2],
              cpu_ms[cpu_ms.size() * 95 / 100], ms.size(), load[0]);
}

// 500 features (the benchmark's scaling run): the initial match uses only finest-level
// keypoints, so 2 x 500 at initialisation gave too few matches (< init.min_matches) on the
// rendered long flight and the map never started. The initialisation extractor now has at least
// init_min_features.
TEST_F(SystemTest, FiveHundredFeaturesInitialiseAndTrack) {
  SlamOptions o = flight_->Options();
  o.orb.num_features = 500;
  Slam slam(o);
  const RunResult r = RunFlight(&slam, *flight_, true);
  ASSERT_GE(r.init_frame, 0) << "never initialised";
  EXPECT_LE(r.init_frame, 20);
  EXPECT_GE(r.tracked_after_init, 0.95 * r.frames_after_init);
  const auto ate = test::AteSim3(r.est, r.truth);
  EXPECT_LT(ate.rmse_m, 0.01 * test::PathLength(r.truth));  // measured 0.031 m over 10.1 m
}

TEST_F(SystemTest, SyncModeIsDeterministic) {
  Slam a(flight_->Options()), b(flight_->Options());
  const RunResult ra = RunFlight(&a, *flight_, false), rb = RunFlight(&b, *flight_, false);
  ASSERT_EQ(ra.est.size(), rb.est.size());
  // Same decisions, same poses up to floating-point summation order (Eigen's vectorised
  // reductions depend on the alignment of heap buffers, so bitwise equality is not promised).
  for (std::size_t i = 0; i < ra.est.size(); ++i) {
    EXPECT_LT((ra.est[i] - rb.est[i]).norm(), 1e-6) << "frame " << i;
    EXPECT_EQ(ra.results[i].new_keyframe, rb.results[i].new_keyframe);
  }
}

TEST_F(SystemTest, ResetDisableAndReconfigure) {
  Slam slam(flight_->Options());
  for (int i = 0; i < 30; ++i) slam.TrackImage(flight_->images[i], flight_->utime_us[i]);
  ASSERT_GT(slam.Snapshot()->keyframes.size(), 0u);
  const int resets = slam.reset_counter();
  slam.Reset();
  EXPECT_EQ(slam.reset_counter(), resets + 1);
  EXPECT_EQ(slam.Snapshot()->keyframes.size(), 0u);
  TrackResult r = slam.TrackImage(flight_->images[30], flight_->utime_us[30]);
  EXPECT_EQ(r.state, TrackingState::kInitializing);
  slam.SetEnabled(false);
  r = slam.TrackImage(flight_->images[31], flight_->utime_us[31]);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.state, TrackingState::kDisabled);
  slam.SetEnabled(true);
  SlamOptions bad = flight_->Options();
  bad.orb.num_features = -5;
  EXPECT_THROW(slam.Reconfigure(bad), ConfigError);
  EXPECT_EQ(slam.options().orb.num_features, 1000) << "old options kept";
  SlamOptions good = flight_->Options();
  good.orb.num_features = 800;
  slam.Reconfigure(good);
  EXPECT_EQ(slam.options().orb.num_features, 800);
  EXPECT_EQ(slam.reset_counter(), resets + 2);
  // Initialises again on the new configuration.
  bool ok = false;
  for (int i = 32; i < 60 && !ok; ++i) {
    ok = slam.TrackImage(flight_->images[i], flight_->utime_us[i]).pose_valid;
  }
  EXPECT_TRUE(ok);
}

}  // namespace
}  // namespace evp::slam
