#include "evp/eval/associate.h"

#include <gtest/gtest.h>

#include <random>

#include "eval_test_util.h"

namespace evp::eval {
namespace {

Trajectory Times(const std::vector<double>& times) {
  Trajectory t;
  for (double s : times) {
    StampedPose p;
    p.t_s = s;
    t.poses.push_back(p);
  }
  return t;
}

TEST(Associate, NearestWithinToleranceDespiteJitter) {
  // Ground truth at 100 Hz, estimate at 30 Hz with +-3 ms jitter: each estimate pairs with the
  // ground-truth pose nearest in time.
  std::vector<double> g, e;
  for (int i = 0; i < 1000; ++i) g.push_back(10.0 + i * 0.01);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.003, 0.003);
  for (int i = 0; i < 300; ++i) e.push_back(10.0 + i / 30.0 + jitter(rng));
  const Trajectory gt = Times(g), est = Times(e);
  const auto pairs = Associate(gt, est, 0.01);
  ASSERT_EQ(pairs.size(), 300u);
  for (const auto& p : pairs) {
    const double t = est.poses[p.est].t_s;
    const std::size_t nearest = std::size_t(std::lround((t - 10.0) / 0.01));
    EXPECT_EQ(p.gt, nearest) << "estimate at " << t;
  }
}

TEST(Associate, OneToOneAndTolerance) {
  // Two estimates near gt 1.0: the closer one wins, the other takes nothing (1.1 is too far).
  const Trajectory gt = Times({1.0, 1.1, 2.0});
  const Trajectory est = Times({0.996, 1.002, 1.05, 2.02});
  const auto pairs = Associate(gt, est, 0.01);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].gt, 0u);
  EXPECT_EQ(pairs[0].est, 1u);
  const auto wide = Associate(gt, est, 0.06);
  ASSERT_EQ(wide.size(), 3u);  // 1.002->1.0, 1.05->1.1, 2.02->2.0
  EXPECT_EQ(wide[1].gt, 1u);
  EXPECT_EQ(wide[1].est, 2u);
  // An offset shifts the estimate's clock.
  EXPECT_EQ(Associate(gt, Times({0.5, 0.6, 1.5}), 0.001, 0.5).size(), 3u);
}

TEST(Associate, NoOverlapIsAnError) {
  const Trajectory gt = Times({1, 2, 3});
  try {
    Associate(gt, Times({10, 11, 12}), 0.01);
    FAIL();
  } catch (const EvalError& e) {
    EXPECT_NE(std::string(e.what()).find("no time overlap"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Associate(gt, Times({1.5, 2.5}), 0.01), EvalError);  // overlap, but no pair
}

}  // namespace
}  // namespace evp::eval
