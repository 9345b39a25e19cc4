// Local and global bundle adjustment on synthetic surveys of a downward camera.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <limits>
#include <random>
#include <set>

#include "evp/slam/optimize/bundle_adjustment.h"
#include "evp/slam/solve/two_view_reconstruction.h"
#include "support/pose_matchers.h"
#include "support/synthetic_scene.h"

namespace evp::slam {
namespace {

struct Survey {
  BundleProblem problem;                   // perturbed initial values
  std::vector<Eigen::Isometry3d> true_poses;
  std::vector<Eigen::Vector3d> true_points;
  std::set<int> outlier_observations;      // indices of corrupted observations
};

// `num_keyframes` poses along a line at 20 m, ground points with 3 m relief, each observation
// with 1 px noise, a fraction replaced by random pixels; free keyframes and all points perturbed.
Survey MakeSurvey(int num_keyframes, int num_points, int num_fixed, double outlier_fraction,
                  uint32_t seed, double rot_rad = 0.003, double trans_m = 0.1,
                  double point_m = 0.15) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  test::SyntheticCamera cam;
  Survey s;
  s.problem.intrinsics = {cam.fx, cam.fy, cam.cx, cam.cy};
  s.true_poses =
      test::LineTrajectory({0, 0}, {3.0 * (num_keyframes - 1), 0}, 20.0, num_keyframes);
  const double len = 3.0 * (num_keyframes - 1);
  s.true_points = test::VolumePoints(num_points, {-14, -14, 0}, {len + 14, 14, 3}, rng);
  for (int k = 0; k < num_keyframes; ++k) {
    BaKeyframe kf;
    kf.id = 100 + k;
    kf.fixed = k < num_fixed;
    kf.cam_from_world = s.true_poses[k];
    if (!kf.fixed) {
      Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
      d.linear() =
          Eigen::AngleAxisd(rot_rad, Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized())
              .toRotationMatrix();
      d.translation() = trans_m * Eigen::Vector3d(n(rng), n(rng), n(rng));
      kf.cam_from_world = d * kf.cam_from_world;
    }
    s.problem.keyframes.push_back(kf);
  }
  std::vector<int> seen(num_points, 0);
  std::vector<BaObservation> obs;
  for (int k = 0; k < num_keyframes; ++k) {
    for (const auto& o : test::ProjectPoints(cam, s.true_poses[k], s.true_points, 1.0,
                                             outlier_fraction, rng)) {
      obs.push_back({k, o.point_index, o.pixel_px, 1.0});
      if (o.outlier) s.outlier_observations.insert(static_cast<int>(obs.size()) - 1);
      ++seen[o.point_index];
    }
  }
  s.problem.observations = obs;
  for (int j = 0; j < num_points; ++j) {
    BaPoint p;
    p.id = 1000 + j;
    p.point_in_world = s.true_points[j] + point_m * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.problem.points.push_back(p);
  }
  return s;
}

void ExpectConvergence(const Survey& s, const BundleAdjustmentOptions& o) {
  const auto& p = s.problem;
  ASSERT_GT(p.observations.size(), 5000u);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = LocalBundleAdjustment(o, p);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("LocalBundleAdjustment: %zu keyframes, %zu points, %zu observations: %.1f ms, "
              "%d iterations, rms %.2f -> %.2f\n",
              p.keyframes.size(), p.points.size(), p.observations.size(), ms, r.iterations,
              r.initial_rms_px, r.final_rms_px);
  ASSERT_TRUE(r.success);
  EXPECT_FALSE(r.aborted);
  EXPECT_LT(r.final_rms_px, 0.3 * r.initial_rms_px);
  EXPECT_LT(r.final_rms_px, 1.5);
  ASSERT_EQ(r.keyframes.size(), p.keyframes.size());
  for (size_t k = 0; k < p.keyframes.size(); ++k) {
    EXPECT_EQ(r.keyframes[k].id, p.keyframes[k].id);
    if (p.keyframes[k].fixed) {
      EXPECT_TRUE(r.keyframes[k].cam_from_world.isApprox(p.keyframes[k].cam_from_world, 0.0));
    }
    EXPECT_TRUE(test::PoseNear(r.keyframes[k].cam_from_world, s.true_poses[k], 0.004, 0.08))
        << "keyframe " << k;
  }
  std::vector<int> views(p.points.size(), 0);
  for (const auto& ob : p.observations) ++views[ob.point_index];
  // Median point error (points seen >= 4 times; a point with half of its observations
  // corrupted may drift away, its observations are then reported as outliers).
  std::vector<double> err, err_initial;
  for (size_t j = 0; j < p.points.size(); ++j) {
    EXPECT_EQ(r.points[j].id, p.points[j].id);
    if (views[j] < 4) continue;
    err.push_back((r.points[j].point_in_world - s.true_points[j]).norm());
    err_initial.push_back((p.points[j].point_in_world - s.true_points[j]).norm());
  }
  ASSERT_GT(err.size(), 500u);
  const size_t mid = err.size() / 2;
  std::nth_element(err.begin(), err.begin() + mid, err.end());
  std::nth_element(err_initial.begin(), err_initial.begin() + mid, err_initial.end());
  std::printf("median point error %.3f m -> %.3f m\n", err_initial[mid], err[mid]);
  EXPECT_LT(err[mid], 0.6 * err_initial[mid]);
  EXPECT_LT(err[mid], 0.15);
  // Outliers: nearly all corrupted observations reported, few good ones.
  const std::set<int> reported(r.outlier_observations.begin(), r.outlier_observations.end());
  int caught = 0;
  for (int i : s.outlier_observations) caught += reported.count(i);
  EXPECT_GT(caught, 0.9 * s.outlier_observations.size());
  EXPECT_LT(reported.size() - caught, 0.08 * p.observations.size());
}

// Local mapping's situation: poses from tracking and freshly triangulated points, a few px off;
// ORB-SLAM's iteration counts (5 + 10).
TEST(LocalBundleAdjustment, ConvergesNearTruthWithFixedKeyframes) {
  ExpectConvergence(MakeSurvey(8, 1500, 2, 0.05, 71), BundleAdjustmentOptions{});
}

// Far from the optimum (~10 px) the Huber phase needs more iterations than ORB-SLAM's 5.
TEST(LocalBundleAdjustment, ConvergesFromLargePerturbationWithMoreIterations) {
  BundleAdjustmentOptions o;
  o.max_iterations_first = 25;
  o.max_iterations_second = 20;
  ExpectConvergence(MakeSurvey(8, 1500, 2, 0.05, 75, 0.01, 0.3, 0.3), o);
}

// The solve must not depend on where the allocator puts things: Ceres orders the blocks of an
// elimination group by address, and separately allocated arrays made runs of evp-slam-run differ
// in the 9th digit, then diverge. Holes of different sizes left in the heap before each run move
// the solver's own allocations; every result must be bit-identical to the first.
TEST(LocalBundleAdjustment, ResultDoesNotDependOnTheHeapLayout) {
  const Survey s = MakeSurvey(8, 400, 2, 0.05, 73);
  const auto reference = LocalBundleAdjustment(BundleAdjustmentOptions{}, s.problem);
  ASSERT_TRUE(reference.success);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 12; ++trial) {
    std::vector<std::vector<char>> blocks;
    std::uniform_int_distribution<int> size(16, 1 << 14);
    for (int i = 0; i < 200; ++i) blocks.emplace_back(static_cast<size_t>(size(rng)));
    for (size_t i = trial % 2; i < blocks.size(); i += 2) std::vector<char>().swap(blocks[i]);
    const auto r = LocalBundleAdjustment(BundleAdjustmentOptions{}, s.problem);
    ASSERT_TRUE(r.success);
    EXPECT_EQ(r.iterations, reference.iterations) << "trial " << trial;
    EXPECT_EQ(r.outlier_observations, reference.outlier_observations) << "trial " << trial;
    for (size_t k = 0; k < r.keyframes.size(); ++k) {
      EXPECT_TRUE(r.keyframes[k].cam_from_world.matrix() ==
                  reference.keyframes[k].cam_from_world.matrix())
          << "trial " << trial << " keyframe " << k;
    }
    for (size_t j = 0; j < r.points.size(); ++j) {
      ASSERT_TRUE(r.points[j].point_in_world == reference.points[j].point_in_world)
          << "trial " << trial << " point " << j;
    }
  }
}

TEST(LocalBundleAdjustment, AbortFlagAndTimeBudgetStopEarly) {
  Survey s = MakeSurvey(8, 1500, 2, 0.05, 72);
  std::atomic<bool> abort{true};
  const auto r = LocalBundleAdjustment(BundleAdjustmentOptions{}, s.problem, &abort);
  EXPECT_TRUE(r.aborted);
  EXPECT_LE(r.iterations, 1);
  BundleAdjustmentOptions tight;
  tight.max_time_s = 1e-4;
  tight.max_iterations_first = 100;
  // The time budget stops the solver after its first iteration or two (timing itself is for
  // bench/, not a test: the iteration count is what the budget decides).
  const auto r2 = LocalBundleAdjustment(tight, s.problem);
  EXPECT_TRUE(r2.aborted);
  EXPECT_LT(r2.iterations, 5);
}

TEST(LocalBundleAdjustment, InvalidProblemsFailCleanly) {
  Survey s = MakeSurvey(3, 200, 1, 0.0, 73);
  BundleAdjustmentOptions o;
  BundleProblem bad = s.problem;
  bad.observations[0].point_index = 100000;
  auto r = LocalBundleAdjustment(o, bad);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.keyframes.size(), bad.keyframes.size());
  bad = s.problem;
  bad.points[3].point_in_world.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(LocalBundleAdjustment(o, bad).success);
  bad = s.problem;
  bad.observations[2].inv_sigma2 = -1.0;
  EXPECT_FALSE(LocalBundleAdjustment(o, bad).success);
  bad = s.problem;
  bad.intrinsics.fx = 0.0;
  EXPECT_FALSE(LocalBundleAdjustment(o, bad).success);
  // Empty problem: nothing to do, but valid.
  EXPECT_TRUE(LocalBundleAdjustment(o, BundleProblem{s.problem.intrinsics, {}, {}, {}}).success);
  // An observation behind its camera is reported as an outlier, the rest is optimized.
  BundleProblem behind = s.problem;
  behind.points.push_back({9999, s.true_poses[0].inverse() * Eigen::Vector3d(0, 0, -5), false});
  behind.observations.push_back(
      {0, static_cast<int>(behind.points.size()) - 1, Eigen::Vector2d(320, 240), 1.0});
  r = LocalBundleAdjustment(o, behind);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.outlier_observations.back(), static_cast<int>(behind.observations.size()) - 1);
}

// Initial map: two-view reconstruction (F, unit baseline) refined by GlobalBundleAdjustment.
TEST(GlobalBundleAdjustment, RefinesTwoViewInitialization) {
  std::mt19937 rng(74);
  test::SyntheticCamera cam;
  const PinholeIntrinsics k{cam.fx, cam.fy, cam.cx, cam.cy};
  const auto c1 = test::DownwardCamFromWorld({0, 0, 20}, 0.2);
  const auto c2 = test::DownwardCamFromWorld({2.0, 0.6, 20.2}, 0.23, 0.02, -0.01);
  const auto points = test::VolumePoints(1500, {-18, -18, 0}, {18, 18, 10}, rng);
  const auto m = test::MatchTwoViews(cam, c1, c2, points, 1.0, 0.1, rng);
  TwoViewOptions to;
  to.ransac.concurrent = false;
  const auto init = ReconstructTwoView(to, k, m.px1, m.px2, {}, 3);
  ASSERT_TRUE(init);
  ASSERT_EQ(init->model, TwoViewModel::kFundamental);
  const Eigen::Isometry3d truth = c2 * c1.inverse();

  BundleProblem p;
  p.intrinsics = k;
  p.keyframes = {{0, Eigen::Isometry3d::Identity(), true}, {1, init->cam2_from_cam1, true}};
  for (size_t i = 0; i < m.px1.size(); ++i) {
    if (!init->triangulated[i]) continue;
    const int j = static_cast<int>(p.points.size());
    p.points.push_back({static_cast<int64_t>(i), init->points_in_cam1[i], false});
    p.observations.push_back({0, j, m.px1[i], 1.0});
    p.observations.push_back({1, j, m.px2[i], 1.0});
  }
  BundleAdjustmentOptions o;
  o.max_iterations_first = 20;
  const auto r = GlobalBundleAdjustment(o, p);  // ignores the fixed flag of keyframe 1
  ASSERT_TRUE(r.success);
  EXPECT_LT(r.final_rms_px, r.initial_rms_px);
  EXPECT_TRUE(r.keyframes[0].cam_from_world.isApprox(Eigen::Isometry3d::Identity(), 0.0));
  const double rot_before = test::RotationDistanceRad(init->cam2_from_cam1.linear(), truth.linear());
  const double rot_after =
      test::RotationDistanceRad(r.keyframes[1].cam_from_world.linear(), truth.linear());
  std::printf("two-view rotation error %.3f deg -> after global BA %.3f deg\n",
              rot_before * 180 / M_PI, rot_after * 180 / M_PI);
  EXPECT_LT(rot_after, 0.15 * M_PI / 180);
  EXPECT_FALSE(r.keyframes[1].cam_from_world.isApprox(init->cam2_from_cam1, 1e-12));
}

}  // namespace
}  // namespace evp::slam
