#include "evp/eval/align.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "eval_test_util.h"
#include "evp/eval/trajectory.h"

namespace evp::eval {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), u(rng));
  return p;
}

TEST(Umeyama, RecoversAKnownSimilarityExactly) {
  const auto src = RandomPoints(50, 1);
  const Eigen::Matrix3d r = testing::SomeRotation();
  const Eigen::Vector3d t(10.0, -4.0, 2.5);
  const double s = 0.37;
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(s * r * p + t);
  const Sim3 a = AlignUmeyama(src, dst, true);
  EXPECT_NEAR(a.scale, s, 1e-9);
  EXPECT_LT((a.rotation - r).norm(), 1e-9);
  EXPECT_LT((a.translation - t).norm(), 1e-9);
  // Rigid alignment of a rigidly moved set is exact too, with scale 1.
  std::vector<Eigen::Vector3d> rigid;
  for (const auto& p : src) rigid.push_back(r * p + t);
  const Sim3 b = AlignUmeyama(src, rigid, false);
  EXPECT_EQ(b.scale, 1.0);
  EXPECT_LT((b.rotation - r).norm(), 1e-9);
  EXPECT_LT((b.translation - t).norm(), 1e-9);
}

TEST(Umeyama, NeverReturnsAReflection) {
  const auto src = RandomPoints(20, 2);
  std::vector<Eigen::Vector3d> mirrored;
  for (const auto& p : src) mirrored.emplace_back(p.x(), p.y(), -p.z());
  const Sim3 a = AlignUmeyama(src, mirrored, true);
  EXPECT_NEAR(a.rotation.determinant(), 1.0, 1e-12);
}

TEST(Umeyama, DegenerateInputIsAnError) {
  const auto src = RandomPoints(2, 3);
  EXPECT_THROW(AlignUmeyama(src, src, true), EvalError);  // fewer than 3
  const std::vector<Eigen::Vector3d> same(10, Eigen::Vector3d(1e3, 2, 3));
  const auto moving = RandomPoints(10, 4);
  EXPECT_THROW(AlignUmeyama(same, moving, false), EvalError);
  EXPECT_THROW(AlignUmeyama(moving, same, true), EvalError);
  EXPECT_THROW(AlignUmeyama(moving, RandomPoints(9, 5), true), EvalError);
}

}  // namespace
}  // namespace evp::eval
