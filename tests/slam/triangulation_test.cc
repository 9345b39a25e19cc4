// Linear triangulation and the checked triangulation used by local mapping.

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "evp/slam/solve/triangulation.h"
#include "support/synthetic_scene.h"

namespace evp::slam {
namespace {

const PinholeIntrinsics kK{400, 400, 320, 240};

TriangulationView View(const Eigen::Isometry3d& cam_from_world, const Eigen::Vector3d& x,
                       const Eigen::Vector2d& noise = Eigen::Vector2d::Zero()) {
  TriangulationView v;
  v.intrinsics = kK;
  v.cam_from_world = cam_from_world;
  v.pixel = kK.Project(cam_from_world * x) + noise;
  return v;
}

TEST(Triangulation, LinearIsExactWithoutNoise) {
  std::mt19937 rng(21);
  const auto c1 = test::DownwardCamFromWorld({0, 0, 20}, 0.1);
  const auto c2 = test::DownwardCamFromWorld({2, 1, 20.5}, 0.15, 0.02);
  for (const auto& x : test::VolumePoints(50, {-5, -5, 0}, {5, 5, 5}, rng)) {
    const auto v1 = View(c1, x), v2 = View(c2, x);
    const auto p = TriangulateLinear(c1.matrix().topRows<3>(), c2.matrix().topRows<3>(),
                                     kK.Unproject(v1.pixel).head<2>(),
                                     kK.Unproject(v2.pixel).head<2>());
    ASSERT_TRUE(p);
    EXPECT_LT((*p - x).norm(), 1e-8);
  }
}

TEST(Triangulation, CheckedAccuracyWithOnePixelNoise) {
  std::mt19937 rng(22);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto c1 = test::DownwardCamFromWorld({0, 0, 20}, 0.0);
  const auto c2 = test::DownwardCamFromWorld({4, 0, 20}, 0.0);  // 20 % baseline, ~11 deg
  TriangulationOptions o;
  double sum_err = 0.0;
  int accepted = 0;
  const auto points = test::PlanePoints(300, -8, 8, -8, 8, 0.0, rng);
  for (const auto& x : points) {
    const double a = n(rng), b = n(rng), c = n(rng), d = n(rng);
    const auto r = TriangulateChecked(o, View(c1, x, {a, b}), View(c2, x, {c, d}));
    if (!r) continue;
    ++accepted;
    sum_err += (r->point_in_world - x).norm();
    EXPECT_LT(r->cos_parallax, o.max_cos_parallax);
  }
  // Depth std-dev ~ Z^2 sigma sqrt(2) / (f b) = 0.35 m at 20 m.
  EXPECT_GT(accepted, 250);
  EXPECT_LT(sum_err / accepted, 0.4);
}

TEST(Triangulation, RejectsLowParallaxBehindAndInconsistent) {
  TriangulationOptions o;
  const auto c1 = test::DownwardCamFromWorld({0, 0, 20}, 0.0);
  const Eigen::Vector3d x(1, 2, 0);
  // Tiny baseline: parallax far below 1 deg.
  const auto c_near = test::DownwardCamFromWorld({0.01, 0, 20}, 0.0);
  EXPECT_FALSE(TriangulateChecked(o, View(c1, x), View(c_near, x)));
  // Large reprojection inconsistency.
  const auto c2 = test::DownwardCamFromWorld({4, 0, 20}, 0.0);
  // (c2 moves along world x = image -y: an offset along image x is off the epipolar line)
  EXPECT_FALSE(TriangulateChecked(o, View(c1, x), View(c2, x, {15, 0})));
  EXPECT_TRUE(TriangulateChecked(o, View(c1, x), View(c2, x)));
  // Rays meeting behind both cameras: pixels of a point above the (downward) cameras.
  const Eigen::Vector3d above(1, 2, 40);
  auto v1 = View(c1, x), v2 = View(c2, x);
  v1.pixel = kK.Project(c1 * above);  // z < 0: the projection formula still gives a pixel
  v2.pixel = kK.Project(c2 * above);
  ASSERT_TRUE(TriangulateLinear(c1.matrix().topRows<3>(), c2.matrix().topRows<3>(),
                                kK.Unproject(v1.pixel).head<2>(),
                                kK.Unproject(v2.pixel).head<2>()));
  EXPECT_FALSE(TriangulateChecked(o, v1, v2));
  // NaN and bad sigma.
  auto bad = View(c2, x);
  bad.pixel.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(TriangulateChecked(o, View(c1, x), bad));
  bad = View(c2, x);
  bad.sigma_px = 0.0;
  EXPECT_FALSE(TriangulateChecked(o, View(c1, x), bad));
  // Identical views.
  EXPECT_FALSE(TriangulateChecked(o, View(c1, x), View(c1, x)));
}

}  // namespace
}  // namespace evp::slam
