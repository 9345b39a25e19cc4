#include "evp/eval/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "eval_test_util.h"

namespace evp::eval {
namespace {

Trajectory Line(int n, double step_m, double rate_hz, double scale = 1.0, double yaw_step_deg = 0) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    StampedPose p;
    p.t_s = i / rate_hz;
    p.world_from_camera.translation() = Eigen::Vector3d(scale * step_m * i, 0, 0);
    p.world_from_camera.linear() =
        Eigen::AngleAxisd(yaw_step_deg * i * M_PI / 180.0, Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    t.poses.push_back(p);
  }
  return t;
}

TEST(Ate, KnownSimilarityIsRemovedExactly) {
  const Trajectory gt = testing::Helix(300, 30.0);
  const Trajectory est =
      testing::Transform(gt, 2.5, testing::SomeRotation(), Eigen::Vector3d(-3, 7, 1));
  AteOptions o;
  o.align = Alignment::kSim3;
  const AteResult r = ComputeAte(gt, est, o);
  EXPECT_EQ(r.error_m.count, 300u);
  EXPECT_LT(r.error_m.rmse, 1e-9);
  EXPECT_NEAR(r.gt_from_est.scale, 1.0 / 2.5, 1e-9);
  EXPECT_LT((r.gt_from_est.rotation - testing::SomeRotation().transpose()).norm(), 1e-9);
  // Rigid alignment cannot remove a scale error.
  o.align = Alignment::kSe3;
  EXPECT_GT(ComputeAte(gt, est, o).error_m.rmse, 0.5);
  // A rigid transform is removed by a rigid alignment.
  const Trajectory moved =
      testing::Transform(gt, 1.0, testing::SomeRotation(), Eigen::Vector3d(-3, 7, 1));
  EXPECT_LT(ComputeAte(gt, moved, o).error_m.rmse, 1e-9);
}

TEST(Ate, StatisticsOfHandComputedErrors) {
  Trajectory gt, est;
  const double xs[4] = {0, 1, 1, 0}, ys[4] = {0, 0, 1, 1};
  for (int i = 0; i < 4; ++i) {
    StampedPose p;
    p.t_s = i;
    p.world_from_camera.translation() = Eigen::Vector3d(xs[i], ys[i], 0);
    gt.poses.push_back(p);
    if (i == 3) p.world_from_camera.translation().z() = 0.4;
    est.poses.push_back(p);
  }
  AteOptions o;
  o.align = Alignment::kNone;
  const AteResult r = ComputeAte(gt, est, o);
  EXPECT_NEAR(r.error_m.rmse, 0.2, 1e-12);
  EXPECT_NEAR(r.error_m.mean, 0.1, 1e-12);
  EXPECT_NEAR(r.error_m.median, 0.0, 1e-12);
  EXPECT_NEAR(r.error_m.max, 0.4, 1e-12);
  EXPECT_NEAR(r.gt_length_m, 3.0, 1e-12);
}

TEST(Ate, DegenerateInputIsAnError) {
  const Trajectory gt = testing::Helix(100, 10.0);
  Trajectory still = gt;
  for (auto& p : still.poses) p.world_from_camera.translation() = Eigen::Vector3d(1, 2, 3);
  AteOptions o;
  EXPECT_THROW(ComputeAte(gt, still, o), EvalError);
  o.align = Alignment::kNone;
  EXPECT_THROW(ComputeAte(gt, still, o), EvalError);
  Trajectory two = gt;
  two.poses.resize(2);
  EXPECT_THROW(ComputeAte(gt, two, o), EvalError);
}

TEST(Rpe, KittiDistanceSegmentsOfAScaledEstimate) {
  // 1 m per frame; the estimate moves 1.1 m per frame: over 2 m the error is 0.2 m = 10 %.
  const Trajectory gt = Line(11, 1.0, 10.0), est = Line(11, 1.0, 10.0, 1.1);
  RpeOptions o;
  o.delta = 2.0;
  o.unit = DeltaUnit::kMetres;
  RpeResult r = ComputeRpe(gt, est, o);
  EXPECT_EQ(r.trans_m.count, 9u);
  EXPECT_NEAR(r.trans_m.rmse, 0.2, 1e-12);
  EXPECT_NEAR(r.trans_percent, 10.0, 1e-10);
  EXPECT_NEAR(r.rot_deg_per_m, 0.0, 1e-12);
  o.step = 3;
  EXPECT_EQ(ComputeRpe(gt, est, o).trans_m.count, 3u);  // starts 0, 3, 6
  // The Sim(3) scale removes it.
  o.step = 1;
  o.align = Alignment::kSim3;
  r = ComputeRpe(gt, est, o);
  EXPECT_NEAR(r.scale, 1.0 / 1.1, 1e-12);
  EXPECT_LT(r.trans_m.max, 1e-12);
  // A segment longer than the path: an error, not a number.
  o.delta = 20.0;
  EXPECT_THROW(ComputeRpe(gt, est, o), EvalError);
}

TEST(Rpe, RotationErrorPerFrameAndPerMetre) {
  // The estimate yaws 2 deg per frame, the ground truth does not: each 1-frame segment has a
  // 2 deg rotation error over 1 m, and a translation error |t_gt - R_i^T t| = 2 sin(i deg).
  const Trajectory gt = Line(10, 1.0, 10.0), est = Line(10, 1.0, 10.0, 1.0, 2.0);
  RpeOptions o;
  o.delta = 1;
  o.unit = DeltaUnit::kFrames;
  const RpeResult r = ComputeRpe(gt, est, o);
  ASSERT_EQ(r.rot_errors_deg.size(), 9u);
  for (std::size_t i = 0; i < 9; ++i) {
    EXPECT_NEAR(r.rot_errors_deg[i], 2.0, 1e-9);
    EXPECT_NEAR(r.trans_errors_m[i], 2.0 * std::sin(double(i) * M_PI / 180.0), 1e-12);
  }
  EXPECT_NEAR(r.rot_deg_per_m, 2.0, 1e-9);
  EXPECT_NEAR(r.rot_deg.rmse, 2.0, 1e-9);
}

TEST(Rpe, TumTimeDelta) {
  // 10 Hz, 1 m/s; delta 1 s = 10 frames: error 0.1 m per segment, 10 % of 1 m.
  const Trajectory gt = Line(51, 0.1, 10.0), est = Line(51, 0.1, 10.0, 1.1);
  RpeOptions o;
  o.delta = 1.0;
  o.unit = DeltaUnit::kSeconds;
  const RpeResult r = ComputeRpe(gt, est, o);
  EXPECT_EQ(r.trans_m.count, 41u);
  EXPECT_NEAR(r.trans_m.mean, 0.1, 1e-9);
  EXPECT_NEAR(r.trans_percent, 10.0, 1e-7);
  o.unit = DeltaUnit::kFrames;
  o.delta = 1.5;
  EXPECT_THROW(ComputeRpe(gt, est, o), EvalError);
}

TEST(Stats, MedianOfEvenAndOddCounts) {
  EXPECT_DOUBLE_EQ(ComputeStats({3, 1, 2}).median, 2.0);
  EXPECT_DOUBLE_EQ(ComputeStats({4, 1, 2, 3}).median, 2.5);
  EXPECT_DOUBLE_EQ(ComputeStats({3, 4}).rmse, std::sqrt(12.5));
}

}  // namespace
}  // namespace evp::eval
