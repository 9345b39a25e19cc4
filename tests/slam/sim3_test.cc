// Umeyama similarity alignment.

#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "evp/slam/solve/sim3.h"
#include "support/synthetic_scene.h"

namespace evp::slam {
namespace {

TEST(Sim3, RecoversSimilarityWithNoise) {
  std::mt19937 rng(41);
  std::normal_distribution<double> n(0.0, 0.01);
  Sim3 truth;
  truth.scale = 2.5;
  truth.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  truth.translation = Eigen::Vector3d(4, -1, 2);
  const auto a = test::VolumePoints(100, {-5, -5, -5}, {5, 5, 5}, rng);
  std::vector<Eigen::Vector3d> b;
  for (const auto& p : a) b.push_back(truth * p + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  const auto s = AlignUmeyama(a, b, true);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->scale, 2.5, 1e-3);
  EXPECT_LT((s->rotation - truth.rotation).norm(), 1e-3);
  EXPECT_LT((s->translation - truth.translation).norm(), 1e-2);
  const Sim3 inv = s->Inverse();
  EXPECT_LT((inv * (*s * a[0]) - a[0]).norm(), 1e-9);
  const auto rigid = AlignUmeyama(a, b, false);
  ASSERT_TRUE(rigid);
  EXPECT_EQ(rigid->scale, 1.0);
  EXPECT_LT((rigid->rotation - truth.rotation).norm(), 1e-3);
}

TEST(Sim3, DegenerateInputs) {
  std::vector<Eigen::Vector3d> a(10, Eigen::Vector3d(1, 1, 1));
  EXPECT_FALSE(AlignUmeyama(a, a, true));  // coincident
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(i, 2.0 * i, 0.0);
  EXPECT_FALSE(AlignUmeyama(line, line, true));  // collinear
  EXPECT_FALSE(AlignUmeyama({}, {}, true));
  std::vector<Eigen::Vector3d> b = line;
  b[3].x() = std::numeric_limits<double>::quiet_NaN();
  line[4].y() = 7;  // not collinear any more
  EXPECT_FALSE(AlignUmeyama(line, b, true));
  b.pop_back();
  EXPECT_FALSE(AlignUmeyama(line, b, true));
}

}  // namespace
}  // namespace evp::slam
