// RefineSim3: two downward views of the same ground from nearly the same place (a loop), the
// similarity between them known; an initial guess with a 5 % scale error and a shifted
// translation is refined back by the reprojection errors, and corrupted matches are flagged.
// The scale is observable only through the parallax between the two cameras (0.5 units apart,
// ground 12 units away), so it comes back to about half a percent (measured 1.0254 for 1.03).
#include "evp/slam/optimize/sim3_optimizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace evp::slam {
namespace {

struct TwoViews {
  PinholeIntrinsics k{500, 500, 320, 190};
  Sim3 cam1_from_cam2;
  std::vector<Sim3Match> matches;
  std::vector<bool> corrupted;
};

// Camera 2 at the origin looking down +z at ground 12 units away; camera 1 nearby, rotated a
// little, and its map 3 % larger (scale drift). Pixels with 0.5 px noise; 10 % of the matches
// get a random pixel in image 1.
TwoViews Make(uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TwoViews v;
  v.cam1_from_cam2.scale = 1.03;
  v.cam1_from_cam2.rotation = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.2, 0.1, 1).normalized())
                                  .toRotationMatrix();
  v.cam1_from_cam2.translation = Eigen::Vector3d(0.4, -0.3, 0.2);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p2(6 * u(rng), 4 * u(rng), 12 + 0.3 * u(rng));
    const Eigen::Vector3d p1 = v.cam1_from_cam2 * p2;
    Sim3Match m;
    m.point_in_cam2 = p2;
    m.point_in_cam1 = p1;
    m.pixel1_px = v.k.Project(p1) + Eigen::Vector2d(noise(rng), noise(rng));
    m.pixel2_px = v.k.Project(p2) + Eigen::Vector2d(noise(rng), noise(rng));
    const bool bad = i % 10 == 0;
    if (bad) m.pixel1_px += Eigen::Vector2d(40 * u(rng) + 30, 40 * u(rng) - 30);
    // Monocular depths are uncertain along the ray: 2 % depth noise on each point.
    m.point_in_cam1 *= 1.0 + 0.02 * noise(rng);
    m.point_in_cam2 *= 1.0 + 0.02 * noise(rng);
    v.matches.push_back(m);
    v.corrupted.push_back(bad);
  }
  return v;
}

TEST(RefineSim3, RecoversScaleAndPoseAndFlagsOutliers) {
  const TwoViews v = Make(3);
  Sim3 initial = v.cam1_from_cam2;
  initial.scale *= 0.95;
  initial.translation += Eigen::Vector3d(0.3, -0.2, 0.5);
  const Sim3RefineResult r = RefineSim3(Sim3RefineOptions{}, v.k, v.k, v.matches, initial);
  ASSERT_TRUE(r.success);
  std::printf("scale %.4f (true %.4f, initial %.4f), translation error %.4f, %d inliers\n",
              r.cam1_from_cam2.scale, v.cam1_from_cam2.scale, initial.scale,
              (r.cam1_from_cam2.translation - v.cam1_from_cam2.translation).norm(),
              r.num_inliers);
  EXPECT_NEAR(r.cam1_from_cam2.scale, v.cam1_from_cam2.scale, 0.005);
  EXPECT_LT((r.cam1_from_cam2.translation - v.cam1_from_cam2.translation).norm(), 0.05);
  EXPECT_LT(Eigen::AngleAxisd(r.cam1_from_cam2.rotation * v.cam1_from_cam2.rotation.transpose())
                .angle(),
            0.002);
  int flagged = 0, good_dropped = 0;
  for (std::size_t i = 0; i < v.matches.size(); ++i) {
    flagged += v.corrupted[i] && !r.inlier[i];
    good_dropped += !v.corrupted[i] && !r.inlier[i];
  }
  EXPECT_EQ(flagged, 20);
  EXPECT_LT(good_dropped, 10);
}

TEST(RefineSim3, ScaleStaysFixedWhenNotEstimated) {
  const TwoViews v = Make(4);
  Sim3 initial = v.cam1_from_cam2;
  initial.scale = 1.0;
  Sim3RefineOptions o;
  o.estimate_scale = false;
  const Sim3RefineResult r = RefineSim3(o, v.k, v.k, v.matches, initial);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.cam1_from_cam2.scale, 1.0);
}

TEST(RefineSim3, BadInputFailsCleanly) {
  TwoViews v = Make(5);
  Sim3 bad = v.cam1_from_cam2;
  bad.scale = 0;
  EXPECT_FALSE(RefineSim3(Sim3RefineOptions{}, v.k, v.k, v.matches, bad).success);
  EXPECT_FALSE(RefineSim3(Sim3RefineOptions{}, v.k, v.k, {v.matches[0], v.matches[1]},
                          v.cam1_from_cam2).success);
  v.matches[3].point_in_cam1.x() = NAN;
  EXPECT_FALSE(RefineSim3(Sim3RefineOptions{}, v.k, v.k, v.matches, v.cam1_from_cam2).success);
}

}  // namespace
}  // namespace evp::slam
