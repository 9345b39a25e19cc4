// evp/common/stats.h: the quantile definition every figure uses.
#include "evp/common/stats.h"

#include <gtest/gtest.h>

namespace evp {
namespace {

TEST(Stats, EmptyIsZero) {
  EXPECT_EQ(Percentile({}, 0.5), 0.0);
  EXPECT_EQ(Median({}), 0.0);
  EXPECT_EQ(Mean({}), 0.0);
}

TEST(Stats, MedianOfOddAndEvenCounts) {
  EXPECT_DOUBLE_EQ(Median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(Median({4, 1, 3, 2}), 2.5);  // mean of the two middle values
}

TEST(Stats, PercentileInterpolatesLinearlyBetweenRanks) {
  // NumPy: np.percentile([10, 20, 30, 40, 50], [0, 25, 90, 99, 100]) = 10, 20, 46, 49.6, 50.
  const std::vector<double> v{50, 10, 40, 20, 30};
  EXPECT_DOUBLE_EQ(Percentile(v, 0.0), 10.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.25), 20.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.9), 46.0);
  EXPECT_NEAR(Percentile(v, 0.99), 49.6, 1e-12);
  EXPECT_DOUBLE_EQ(Percentile(v, 1.0), 50.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 2.0), 50.0);   // clamped
  EXPECT_DOUBLE_EQ(Percentile(v, -1.0), 10.0);  // clamped
}

TEST(Stats, SingleSampleIsEveryQuantile) {
  EXPECT_DOUBLE_EQ(Percentile({7.5}, 0.0), 7.5);
  EXPECT_DOUBLE_EQ(Percentile({7.5}, 0.99), 7.5);
  EXPECT_DOUBLE_EQ(Mean({1, 2, 6}), 3.0);
}

}  // namespace
}  // namespace evp
