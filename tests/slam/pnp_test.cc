// RANSAC PnP (relocalization) with outliers.

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "evp/slam/solve/pnp.h"
#include "support/pose_matchers.h"
#include "support/synthetic_scene.h"

namespace evp::slam {
namespace {

struct Data {
  test::SyntheticCamera camera;
  Eigen::Isometry3d cam_from_world;
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> px;
  std::vector<bool> outlier;
};

Data Make(double outlier_fraction, uint32_t seed, bool planar) {
  std::mt19937 rng(seed);
  Data d;
  d.cam_from_world = test::DownwardCamFromWorld({3, -2, 25}, 0.7, 0.05, -0.03);
  const auto world = planar ? test::PlanePoints(800, -20, 25, -25, 20, 0.0, rng)
                            : test::VolumePoints(800, {-20, -25, 0}, {25, 20, 8}, rng);
  for (const auto& o :
       test::ProjectPoints(d.camera, d.cam_from_world, world, 1.0, outlier_fraction, rng)) {
    d.points.push_back(world[o.point_index]);
    d.px.push_back(o.pixel_px);
    d.outlier.push_back(o.outlier);
  }
  return d;
}

PinholeIntrinsics K(const test::SyntheticCamera& c) { return {c.fx, c.fy, c.cx, c.cy}; }

TEST(Pnp, RecoversPoseWithFortyPercentOutliers) {
  for (bool planar : {true, false}) {
    Data d = Make(0.4, 31, planar);
    ASSERT_GT(d.points.size(), 200u);
    const auto r = SolvePnpRansac(PnpOptions{}, K(d.camera), d.points, d.px, {}, 5);
    ASSERT_TRUE(r) << "planar " << planar;
    EXPECT_TRUE(test::PoseNear(r->cam_from_world, d.cam_from_world, 0.003, 0.15))
        << "planar " << planar;
    int true_in = 0, found = 0, false_in = 0;
    for (size_t i = 0; i < d.points.size(); ++i) {
      true_in += !d.outlier[i];
      found += r->inliers[i] && !d.outlier[i];
      false_in += r->inliers[i] && d.outlier[i];
    }
    EXPECT_GT(found, 0.9 * true_in);
    EXPECT_LT(false_in, 0.02 * d.points.size());
    EXPECT_EQ(r->num_inliers, found + false_in);
  }
}

TEST(Pnp, DeterministicForSeed) {
  Data d = Make(0.3, 32, false);
  const auto a = SolvePnpRansac(PnpOptions{}, K(d.camera), d.points, d.px, {}, 9);
  const auto b = SolvePnpRansac(PnpOptions{}, K(d.camera), d.points, d.px, {}, 9);
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(a->cam_from_world.isApprox(b->cam_from_world));
  EXPECT_EQ(a->inliers, b->inliers);
}

TEST(Pnp, BadInputsGiveNullopt) {
  const PinholeIntrinsics k{400, 400, 320, 240};
  const PnpOptions o;
  EXPECT_FALSE(SolvePnpRansac(o, k, {}, {}, {}, 1));
  std::vector<Eigen::Vector3d> p(3, Eigen::Vector3d(0, 0, 10));
  std::vector<Eigen::Vector2d> x(3, Eigen::Vector2d(320, 240));
  EXPECT_FALSE(SolvePnpRansac(o, k, p, x, {}, 1));  // too few
  // All points identical.
  p.assign(50, Eigen::Vector3d(1, 2, 10));
  x.assign(50, Eigen::Vector2d(300, 200));
  EXPECT_FALSE(SolvePnpRansac(o, k, p, x, {}, 1));
  // Size mismatch and NaN.
  Data d = Make(0.0, 33, true);
  auto px = d.px;
  px.pop_back();
  EXPECT_FALSE(SolvePnpRansac(o, k, d.points, px, {}, 1));
  px = d.px;
  px[0].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(SolvePnpRansac(o, k, d.points, px, {}, 1));
  // Pure noise: no consistent pose with 15 inliers.
  std::mt19937 rng(34);
  std::uniform_real_distribution<double> u(0, 1);
  for (auto& q : px) q = Eigen::Vector2d(640 * u(rng), 480 * u(rng));
  EXPECT_FALSE(SolvePnpRansac(o, k, d.points, px, {}, 1));
}

}  // namespace
}  // namespace evp::slam
