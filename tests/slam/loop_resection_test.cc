// ResectLoop: a downward camera back over ground it mapped before (a loop). The current map has
// drifted from the loop map by a known similarity; the current keyframe's keypoints see loop
// points (pixels with noise, 10 % outliers) and, for most of them, points of the current map
// with monocular depth noise. From a poor initial transform (a 3D-3D fit off by 0.3 m and 3 %
// in scale) the resection brings the keyframe back onto its true pose in the loop map.
#include "evp/slam/loop/loop_resection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "evp/slam/loop/sim3_poses.h"
#include "support/synthetic_scene.h"

namespace evp::slam {
namespace {

struct LoopScene {
  PinholeIntrinsics k;
  Eigen::Isometry3d cam_from_loop;     ///< the truth (loop map = world, m)
  Eigen::Isometry3d cam_from_current;  ///< the keyframe's pose in the drifted current map
  Sim3 loop_from_current;              ///< the drift: current map -> loop map
  std::vector<LoopObservation> observations;
  std::vector<bool> outlier;
};

// Ground at z = 0 with 0.3 m relief, the camera 12 m above it; the current map is the loop map
// moved by `drift` (x_loop = drift * x_current). 70 % of the keypoints also have a current
// point, its depth off by 2 % (monocular triangulation).
LoopScene Make(const Sim3& drift, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  test::SyntheticCamera cam;
  LoopScene s;
  s.k = {cam.fx, cam.fy, cam.cx, cam.cy};
  s.cam_from_loop = test::DownwardCamFromWorld({1, 2, 12}, 0.3, 0.02, -0.01);
  s.loop_from_current = drift;
  // x_cam (loop units) = scale * x_cam (current units): cam_from_current is rigid.
  Sim3 shrink;
  shrink.scale = 1.0 / drift.scale;
  s.cam_from_current = RigidOf(shrink * ToSim3(s.cam_from_loop) * drift);
  const auto ground = test::VolumePoints(600, {-12, -10, -0.3}, {14, 14, 0.0}, rng);
  const Sim3 current_from_loop = drift.Inverse();
  for (const auto& o : test::ProjectPoints(cam, s.cam_from_loop, ground, 0.7, 0.1, rng)) {
    LoopObservation lo;
    lo.loop = {ground[o.point_index], o.pixel_px, 1.0};
    if (o.point_index % 10 < 7) {
      const Eigen::Vector3d in_cam = s.cam_from_current * (current_from_loop * ground[o.point_index]);
      lo.current_point_in_world = s.cam_from_current.inverse() * (in_cam * (1.0 + 0.02 * noise(rng)));
    }
    s.observations.push_back(lo);
    s.outlier.push_back(o.outlier);
  }
  return s;
}

Sim3 Drift() {
  Sim3 d;
  d.scale = 1.03;
  d.rotation = Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, -0.2, 1).normalized()).toRotationMatrix();
  d.translation = Eigen::Vector3d(0.4, -0.25, 0.15);
  return d;
}

// The initial guess: the drift off by 0.3 m, 3 % in scale and 1 degree.
Sim3 Perturbed(const Sim3& truth) {
  Sim3 p = truth;
  p.scale *= 0.97;
  p.rotation = Eigen::AngleAxisd(0.017, Eigen::Vector3d::UnitX()).toRotationMatrix() * p.rotation;
  p.translation += Eigen::Vector3d(0.2, 0.15, -0.15);
  return p;
}

double CentreErrorM(const LoopScene& s, const Sim3& loop_from_current) {
  const Eigen::Vector3d c = s.cam_from_current.inverse().translation();
  return (loop_from_current * c - s.loop_from_current * c).norm();
}

TEST(ResectLoop, RecoversTheDriftFromAPoorInitialTransform) {
  const LoopScene s = Make(Drift(), 1);
  const Sim3 initial = Perturbed(s.loop_from_current);
  const auto r = ResectLoop(LoopResectionOptions{}, s.k, s.cam_from_current, initial,
                            s.observations, true);
  ASSERT_TRUE(r.has_value());
  const double before = CentreErrorM(s, initial), after = CentreErrorM(s, r->loop_from_current);
  std::printf("%zu observations, %d inliers, %d scale pairs; keyframe centre error %.3f -> %.4f m; "
              "scale %.4f (true %.4f, initial %.4f)\n",
              s.observations.size(), r->num_inliers, r->scale_pairs, before, after,
              r->loop_from_current.scale, s.loop_from_current.scale, initial.scale);
  EXPECT_LT(after, 0.03);  // about a pixel on the ground (measured 0.005-0.017 m over seeds)
  EXPECT_NEAR(r->loop_from_current.scale, s.loop_from_current.scale, 0.003);
  EXPECT_LT(Eigen::AngleAxisd(r->cam_from_loop.rotation() * s.cam_from_loop.rotation().transpose())
                .angle(),
            0.002);
  // A point of the current map lands on its loop point (the relief's scale is right too).
  const Eigen::Vector3d p_loop(3, 4, -0.2);
  const Eigen::Vector3d p_current = s.loop_from_current.Inverse() * p_loop;
  EXPECT_LT((r->loop_from_current * p_current - p_loop).norm(), 0.05);
  int flagged = 0, good_dropped = 0;
  for (std::size_t i = 0; i < s.observations.size(); ++i) {
    flagged += s.outlier[i] && !r->inlier[i];
    good_dropped += !s.outlier[i] && !r->inlier[i];
  }
  int outliers = 0;
  for (bool o : s.outlier) outliers += o;
  EXPECT_GE(flagged, outliers * 9 / 10);
  EXPECT_LT(good_dropped, static_cast<int>(s.observations.size()) / 20);
}

TEST(ResectLoop, ScaleIsOneWithoutEstimateScale) {
  Sim3 rigid = Drift();
  rigid.scale = 1.0;
  const LoopScene s = Make(rigid, 2);
  Sim3 initial = Perturbed(rigid);
  initial.scale = 1.0;
  const auto r = ResectLoop(LoopResectionOptions{}, s.k, s.cam_from_current, initial,
                            s.observations, false);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->loop_from_current.scale, 1.0);
  EXPECT_LT(CentreErrorM(s, r->loop_from_current), 0.02);
}

TEST(ResectLoop, BadInputFailsCleanly) {
  const LoopScene s = Make(Drift(), 3);
  Sim3 bad = s.loop_from_current;
  bad.scale = NAN;
  EXPECT_FALSE(ResectLoop({}, s.k, s.cam_from_current, bad, s.observations, true));
  bad = s.loop_from_current;
  bad.translation.x() = INFINITY;
  EXPECT_FALSE(ResectLoop({}, s.k, s.cam_from_current, bad, s.observations, true));
  // Too few observations for min_inliers.
  const std::vector<LoopObservation> few(s.observations.begin(), s.observations.begin() + 10);
  EXPECT_FALSE(ResectLoop({}, s.k, s.cam_from_current, s.loop_from_current, few, true));
  // A scale needs points of the current map.
  std::vector<LoopObservation> no_current = s.observations;
  for (auto& o : no_current) o.current_point_in_world.reset();
  EXPECT_FALSE(ResectLoop({}, s.k, s.cam_from_current, s.loop_from_current, no_current, true));
  EXPECT_TRUE(ResectLoop({}, s.k, s.cam_from_current, s.loop_from_current, no_current, false));
  // A NaN loop point is an outlier, not a crash.
  std::vector<LoopObservation> nan_point = s.observations;
  nan_point[0].loop.point_in_world.x() = NAN;
  const auto r = ResectLoop({}, s.k, s.cam_from_current, s.loop_from_current, nan_point, true);
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->inlier[0]);
  EXPECT_TRUE(std::isfinite(r->loop_from_current.scale));
}

}  // namespace
}  // namespace evp::slam
