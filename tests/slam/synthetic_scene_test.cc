// The synthetic scene generator itself: camera mounting, trajectories, noise and outliers.

#include <gtest/gtest.h>

#include <random>

#include "support/pose_matchers.h"
#include "support/synthetic_scene.h"

namespace evp::test {
namespace {

TEST(SyntheticScene, DownwardCameraMounting) {
  // Body at 20 m, yaw 0: body forward = world x (east). A ground point ahead of the drone is in
  // the upper half of the image (image top = body forward); one to the left (world +y) is in the
  // left half.
  const SyntheticCamera cam;
  const auto c = DownwardCamFromWorld({0, 0, 20}, 0.0);
  const Eigen::Vector2d ahead = cam.Project(c * Eigen::Vector3d(5, 0, 0));
  EXPECT_NEAR(ahead.x(), cam.cx, 1e-9);
  EXPECT_LT(ahead.y(), cam.cy);
  const Eigen::Vector2d left = cam.Project(c * Eigen::Vector3d(0, 5, 0));
  EXPECT_LT(left.x(), cam.cx);
  EXPECT_NEAR((c * Eigen::Vector3d(0, 0, 0)).z(), 20.0, 1e-12);  // optical axis points down
  EXPECT_NEAR(BodyFromCameraRotation().determinant(), 1.0, 1e-12);
}

TEST(SyntheticScene, Trajectories) {
  const auto circle = CircleTrajectory({1, 2}, 10.0, 30.0, 2 * M_PI, 37);
  ASSERT_EQ(circle.size(), 37u);
  for (const auto& p : circle) {
    const Eigen::Vector3d centre = p.inverse().translation();
    EXPECT_NEAR((centre.head<2>() - Eigen::Vector2d(1, 2)).norm(), 10.0, 1e-9);
    EXPECT_NEAR(centre.z(), 30.0, 1e-9);
  }
  EXPECT_TRUE(PoseNear(circle.front(), circle.back(), 1e-9, 1e-9));
  const auto mower = LawnmowerTrajectory({0, 0}, 50.0, 10.0, 3, 6, 25.0);
  ASSERT_EQ(mower.size(), 18u);
  EXPECT_NEAR(mower[5].inverse().translation().x(), 50.0, 1e-9);  // end of leg 1
  EXPECT_NEAR(mower[6].inverse().translation().x(), 50.0, 1e-9);  // leg 2 starts there
  EXPECT_NEAR(mower[6].inverse().translation().y(), 10.0, 1e-9);
  EXPECT_NEAR(mower[11].inverse().translation().x(), 0.0, 1e-9);
  const auto line = LineTrajectory({0, 0}, {10, 0}, 20.0, 11);
  EXPECT_NEAR((line[1].inverse().translation() - line[0].inverse().translation()).norm(), 1.0,
              1e-9);
}

TEST(SyntheticScene, NoiseAndOutlierFractions) {
  std::mt19937 rng(81);
  const SyntheticCamera cam;
  const auto c = DownwardCamFromWorld({0, 0, 20}, 0.3);
  const auto points = PlanePoints(4000, -15, 15, -15, 15, 0.0, rng);
  const auto obs = ProjectPoints(cam, c, points, 1.0, 0.25, rng);
  ASSERT_GT(obs.size(), 2000u);
  int outliers = 0;
  double sum2 = 0.0;
  int n = 0;
  for (const auto& o : obs) {
    EXPECT_TRUE(cam.InImage(o.pixel_px) || !o.outlier);
    if (o.outlier) {
      ++outliers;
      continue;
    }
    sum2 += (o.pixel_px - cam.Project(c * points[o.point_index])).squaredNorm();
    ++n;
  }
  EXPECT_NEAR(static_cast<double>(outliers) / obs.size(), 0.25, 0.03);
  EXPECT_NEAR(sum2 / n, 2.0, 0.15);  // 1 px per coordinate
  // Same seed, same scene.
  std::mt19937 a(5), b(5);
  EXPECT_EQ(PlanePoints(10, 0, 1, 0, 1, 0, a), PlanePoints(10, 0, 1, 0, 1, 0, b));
}

}  // namespace
}  // namespace evp::test
