#include "evp/slam/feature/feature_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace evp::slam {
namespace {

std::vector<cv::KeyPoint> RandomKeypoints(int n, const ImageBounds& b, int levels, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> x(static_cast<float>(b.min_x), static_cast<float>(b.max_x));
  std::uniform_real_distribution<float> y(static_cast<float>(b.min_y), static_cast<float>(b.max_y));
  std::uniform_int_distribution<int> level(0, levels - 1);
  std::vector<cv::KeyPoint> kps(n);
  for (auto& kp : kps) {
    kp.pt = {x(rng), y(rng)};
    kp.octave = level(rng);
  }
  return kps;
}

// The reference answer: every keypoint tested.
std::vector<std::size_t> BruteForce(const std::vector<cv::KeyPoint>& kps, const ImageBounds& b,
                                    double x, double y, double r, int min_level, int max_level) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const cv::KeyPoint& kp = kps[i];
    if (!b.Contains(kp.pt.x, kp.pt.y)) continue;
    if (min_level >= 0 && kp.octave < min_level) continue;
    if (max_level >= 0 && kp.octave > max_level) continue;
    if (std::abs(kp.pt.x - x) < r && std::abs(kp.pt.y - y) < r) out.push_back(i);
  }
  return out;
}

TEST(FeatureGridTest, AreaQueriesMatchBruteForce) {
  // Bounds like an undistorted image: not starting at 0.
  const ImageBounds bounds{-23.5, 780.2, -14.0, 495.5};
  const std::vector<cv::KeyPoint> kps = RandomKeypoints(3000, bounds, 8, 51);
  FeatureGrid grid(bounds);
  EXPECT_EQ(grid.cols(), 64);
  EXPECT_EQ(grid.rows(), 48);
  grid.Assign(kps);
  EXPECT_EQ(grid.size(), kps.size());
  std::mt19937 rng(52);
  std::uniform_real_distribution<double> x(bounds.min_x - 50, bounds.max_x + 50);
  std::uniform_real_distribution<double> y(bounds.min_y - 50, bounds.max_y + 50);
  std::uniform_real_distribution<double> r(0.0, 120.0);
  std::uniform_int_distribution<int> level(-1, 7);
  for (int q = 0; q < 2000; ++q) {
    const double qx = x(rng), qy = y(rng), qr = r(rng);
    int lo = level(rng), hi = level(rng);
    if (lo >= 0 && hi >= 0 && lo > hi) std::swap(lo, hi);
    std::vector<std::size_t> got = grid.GetFeaturesInArea(qx, qy, qr, lo, hi);
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, BruteForce(kps, bounds, qx, qy, qr, lo, hi))
        << "query " << qx << "," << qy << " r " << qr << " levels " << lo << ".." << hi;
  }
}

TEST(FeatureGridTest, PointsOutsideTheBoundsAreNeverReturned) {
  const ImageBounds bounds{0, 640, 0, 480};
  std::vector<cv::KeyPoint> kps(4);
  kps[0].pt = {-1.0f, 10.0f};
  kps[1].pt = {640.0f, 10.0f};  // max is exclusive
  kps[2].pt = {639.9f, 479.9f};
  kps[3].pt = {0.0f, 0.0f};
  FeatureGrid grid(bounds, 10, 8);
  grid.Assign(kps);
  std::vector<std::size_t> all = grid.GetFeaturesInArea(320, 240, 1000);
  std::sort(all.begin(), all.end());
  EXPECT_EQ(all, (std::vector<std::size_t>{2, 3}));
  int c, r;
  EXPECT_TRUE(grid.CellOf(639.9, 479.9, &c, &r));
  EXPECT_EQ(c, 9);
  EXPECT_EQ(r, 7);
  EXPECT_FALSE(grid.CellOf(-0.1, 5, &c, &r));
  EXPECT_EQ(grid.cell(9, 7), std::vector<std::size_t>{2});
}

TEST(FeatureGridTest, EmptyGridAndDegenerateQueries) {
  FeatureGrid empty;
  EXPECT_TRUE(empty.GetFeaturesInArea(1, 1, 10).empty());
  FeatureGrid grid(ImageBounds{0, 100, 0, 100}, 4, 4);
  std::vector<cv::KeyPoint> kps(1);
  kps[0].pt = {50.0f, 50.0f};
  grid.Assign(kps);
  EXPECT_TRUE(grid.GetFeaturesInArea(50, 50, 0.0).empty());  // strict window
  EXPECT_TRUE(grid.GetFeaturesInArea(50, 50, -3.0).empty());
  EXPECT_TRUE(grid.GetFeaturesInArea(std::nan(""), 50, 3.0).empty());
  EXPECT_EQ(grid.GetFeaturesInArea(50.5, 49.5, 1.0).size(), 1u);
  // Re-assigning replaces the content.
  grid.Assign({});
  EXPECT_TRUE(grid.GetFeaturesInArea(50, 50, 10).empty());
}

}  // namespace
}  // namespace evp::slam
