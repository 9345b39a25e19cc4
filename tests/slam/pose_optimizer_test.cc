// Motion-only BA: convergence from a perturbed pose, outlier flags, bad input, and timing
// (hand-written Gauss-Newton vs the same problem in Ceres with PoseReprojectionCost).

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <random>

#include "evp/slam/optimize/pose_optimizer.h"
#include "evp/slam/optimize/pose_reprojection_cost.h"
#include "support/pose_matchers.h"
#include "support/synthetic_scene.h"

namespace evp::slam {
namespace {

struct Data {
  PinholeIntrinsics k;
  Eigen::Isometry3d truth;
  std::vector<PoseObservation> obs;
  std::vector<bool> outlier;
};

Data Make(int num_points, double outlier_fraction, uint32_t seed) {
  std::mt19937 rng(seed);
  test::SyntheticCamera cam;
  Data d;
  d.k = {cam.fx, cam.fy, cam.cx, cam.cy};
  d.truth = test::DownwardCamFromWorld({2, 1, 30}, 0.4, 0.03, 0.02);
  const auto world = test::VolumePoints(num_points * 2, {-22, -18, 0}, {26, 20, 4}, rng);
  for (const auto& o : test::ProjectPoints(cam, d.truth, world, 1.0, outlier_fraction, rng)) {
    if (static_cast<int>(d.obs.size()) == num_points) break;
    d.obs.push_back({world[o.point_index], o.pixel_px, 1.0});
    d.outlier.push_back(o.outlier);
  }
  return d;
}

Eigen::Isometry3d Perturb(const Eigen::Isometry3d& pose, double rot_rad, double trans_m) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.linear() = Eigen::AngleAxisd(rot_rad, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  d.translation() = trans_m * Eigen::Vector3d(0.6, -0.8, 0.0);
  return d * pose;
}

TEST(OptimizePose, ConvergesFromPerturbedPoseAndFlagsOutliers) {
  Data d = Make(400, 0.2, 61);
  ASSERT_EQ(d.obs.size(), 400u);
  const auto r = OptimizePose(PoseOptimizerOptions{}, d.k, Perturb(d.truth, 0.03, 0.8), d.obs);
  ASSERT_TRUE(r);
  EXPECT_TRUE(test::PoseNear(r->cam_from_world, d.truth, 0.002, 0.1));
  int true_out = 0, caught = 0, false_alarm = 0, true_in = 0;
  for (size_t i = 0; i < d.obs.size(); ++i) {
    true_out += d.outlier[i];
    true_in += !d.outlier[i];
    caught += d.outlier[i] && r->outliers[i];
    false_alarm += !d.outlier[i] && r->outliers[i];
  }
  EXPECT_GT(caught, 0.95 * true_out);
  EXPECT_LT(false_alarm, 0.1 * true_in);  // chi2 5.991: ~5 % of true inliers by design
  EXPECT_EQ(r->num_inliers,
            static_cast<int>(std::count(r->outliers.begin(), r->outliers.end(), false)));
  EXPECT_LT(r->inlier_rms_px, 1.6);
  const Eigen::Matrix3d rot = r->cam_from_world.linear();
  EXPECT_LT((rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(rot.determinant(), 1.0, 1e-12);
}

TEST(OptimizePose, InitialOutliersAreReclassified) {
  Data d = Make(200, 0.0, 62);
  std::vector<bool> initial(d.obs.size(), false);
  for (size_t i = 0; i < initial.size(); i += 3) initial[i] = true;  // wrongly flagged
  const auto r = OptimizePose(PoseOptimizerOptions{}, d.k, d.truth, d.obs, &initial);
  ASSERT_TRUE(r);
  EXPECT_GT(r->num_inliers, 0.9 * d.obs.size());
  EXPECT_TRUE(test::PoseNear(r->cam_from_world, d.truth, 0.002, 0.1));
}

TEST(OptimizePose, BadInputs) {
  Data d = Make(50, 0.0, 63);
  PoseOptimizerOptions o;
  std::vector<PoseObservation> two(d.obs.begin(), d.obs.begin() + 2);
  EXPECT_FALSE(OptimizePose(o, d.k, d.truth, two));
  EXPECT_FALSE(OptimizePose(o, d.k, d.truth, {}));
  Eigen::Isometry3d nan_pose = d.truth;
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(OptimizePose(o, d.k, nan_pose, d.obs));
  std::vector<bool> wrong_size(3, false);
  EXPECT_FALSE(OptimizePose(o, d.k, d.truth, d.obs, &wrong_size));
  // A NaN observation and one behind the camera are outliers, the rest still converges.
  auto obs = d.obs;
  obs[0].pixel_px.x() = std::numeric_limits<double>::quiet_NaN();
  obs[1].point_in_world = d.truth.inverse() * Eigen::Vector3d(0, 0, -10);
  const auto r = OptimizePose(o, d.k, Perturb(d.truth, 0.01, 0.3), obs);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->outliers[0]);
  EXPECT_TRUE(r->outliers[1]);
  // ~48 observations with 1 px noise: the optimum itself is ~0.003 rad from the truth.
  EXPECT_TRUE(test::PoseNear(r->cam_from_world, d.truth, 0.007, 0.15));
  // All points identical: degenerate, but must not crash or produce NaN.
  std::vector<PoseObservation> same(20, d.obs[5]);
  const auto s = OptimizePose(o, d.k, d.truth, same);
  if (s) {
    EXPECT_TRUE(s->cam_from_world.matrix().allFinite());
  }
}

// The Ceres version of the same robust problem (one round), for comparison.
Eigen::Isometry3d CeresPose(const Data& d, const Eigen::Isometry3d& init, int iterations) {
  Eigen::Quaterniond q(init.linear());
  Eigen::Vector3d t = init.translation();
  ceres::Problem problem;
  for (const auto& o : d.obs) {
    problem.AddResidualBlock(new PoseReprojectionCost(d.k, o.point_in_world, o.pixel_px, 1.0),
                             new ceres::HuberLoss(std::sqrt(5.991)), q.coeffs().data(), t.data());
  }
  problem.SetManifold(q.coeffs().data(), new ceres::EigenQuaternionManifold);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = iterations;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = q.normalized().toRotationMatrix();
  out.translation() = t;
  return out;
}

TEST(OptimizePose, FiveHundredPointsWithOutliersAgainstCeresHuber) {
  Data d = Make(500, 0.2, 64);
  ASSERT_EQ(d.obs.size(), 500u);
  const Eigen::Isometry3d init = Perturb(d.truth, 0.01, 0.3);
  const int runs = 50;
  using Clock = std::chrono::steady_clock;
  auto t0 = Clock::now();
  std::optional<PoseOptimizationResult> r;
  for (int i = 0; i < runs; ++i) r = OptimizePose(PoseOptimizerOptions{}, d.k, init, d.obs);
  const double gn_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / runs;
  ASSERT_TRUE(r);
  t0 = Clock::now();
  Eigen::Isometry3d c;
  for (int i = 0; i < runs; ++i) c = CeresPose(d, init, 40);
  const double ceres_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / runs;
  std::printf("OptimizePose 500 obs (20%% outliers): %.3f ms; Ceres Huber 40 it: %.3f ms\n",
              gn_ms, ceres_ms);
  EXPECT_TRUE(test::PoseNear(r->cam_from_world, d.truth, 0.002, 0.1));
  EXPECT_TRUE(test::PoseNear(c, d.truth, 0.003, 0.2));
  // The times are printed for comparison only: tracking time is measured in bench/ (evp-slam-run
  // --stats, bench/run-all), never asserted in a test.
}

}  // namespace
}  // namespace evp::slam
