// Timings of the front end, printed (never asserted: machines differ). Run the Release build:
//   build/bin/slam_orb_timing   (or ctest -R slam_orb_timing -V)

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "evp/slam/feature/feature_grid.h"
#include "evp/slam/feature/orb_extractor.h"
#include "evp/slam/match/brute_force_matcher.h"
#include "evp/slam/match/init_matcher.h"
#include "evp/slam/match/triangulation_matcher.h"
#include "texture_util.h"

namespace evp::slam {
namespace {

constexpr int kRuns = 30;

double MedianMs(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double ThreadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// Median wall time, ms; `cpu_ms` gets the median CPU time of this thread (robust to other
// processes sharing the machine; OpenCV runs single-threaded in this test).
template <class F>
double TimeMs(F&& f, double* cpu_ms = nullptr) {
  std::vector<double> wall, cpu;
  for (int i = 0; i < kRuns; ++i) {
    const double c0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    wall.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    cpu.push_back(ThreadCpuMs() - c0);
  }
  if (cpu_ms) *cpu_ms = MedianMs(cpu);
  return MedianMs(wall);
}

class OrbTimingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    threads_ = cv::getNumThreads();
    cv::setNumThreads(1);  // one core, as the budget says
  }
  void TearDown() override { cv::setNumThreads(threads_); }
  int threads_ = 1;
};

void TimeExtraction(const char* what, const cv::Mat& image, int num_features) {
  OrbOptions options;
  options.num_features = num_features;
  OrbExtractor orb(options);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  ASSERT_TRUE(orb.Extract(image, &kps, &desc));  // warm-up
  double cpu = 0.0;
  const double ms = TimeMs([&] { orb.Extract(image, &kps, &desc); }, &cpu);
  std::printf(
      "[timing] ORB %s %dx%d, %d requested: %zu keypoints, median wall %.2f ms, "
      "thread CPU %.2f ms over %d runs\n",
      what, image.cols, image.rows, num_features, kps.size(), ms, cpu, kRuns);
  EXPECT_GT(kps.size(), 0u);
}

TEST_F(OrbTimingTest, Extraction) {
  TimeExtraction("texture", testing::MakeTexture(640, 380, 31), 1000);
  TimeExtraction("texture", testing::MakeTexture(1226, 370, 32), 2000);
  const cv::Mat kitti = testing::LoadSharedGray("kitti07/image_0/000000.png");
  if (kitti.empty()) {
    std::printf("[timing] kitti07 not found under $EVP_SHARED_DATA: KITTI timing skipped\n");
    return;
  }
  TimeExtraction("kitti07/000000", kitti, 2000);
  cv::Mat small;
  cv::resize(kitti, small, cv::Size(640, 380), 0, 0, cv::INTER_AREA);
  TimeExtraction("kitti07/000000 resized", small, 1000);
}

TEST_F(OrbTimingTest, Matching) {
  const cv::Mat a = testing::LoadSharedGray("kitti07/image_0/000000.png");
  const cv::Mat b = testing::LoadSharedGray("kitti07/image_0/000001.png");
  if (a.empty() || b.empty()) GTEST_SKIP() << "kitti07 not found under $EVP_SHARED_DATA";
  OrbOptions options;
  options.num_features = 2000;
  OrbExtractor orb(options);
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, db;
  ASSERT_TRUE(orb.Extract(a, &ka, &da));
  ASSERT_TRUE(orb.Extract(b, &kb, &db));
  FeatureGrid grid(ImageBounds{0, double(b.cols), 0, double(b.rows)});
  grid.Assign(kb);
  MatcherOptions mo;
  std::vector<int> matches;
  int n_init = 0, n_bf = 0;
  double init_cpu = 0.0, bf_cpu = 0.0;
  const double init_ms = TimeMs(
      [&] {
        std::vector<cv::Point2f> prev(ka.size());
        for (std::size_t i = 0; i < ka.size(); ++i) prev[i] = ka[i].pt;
        n_init = MatchForInitialization(mo, FeatureView(ka, da), FeatureView(kb, db, &grid), &prev,
                                        &matches);
      },
      &init_cpu);
  const double bf_ms = TimeMs(
      [&] { n_bf = MatchBruteForce(mo, FeatureView(ka, da), {}, FeatureView(kb, db), &matches); },
      &bf_cpu);
  // Triangulation search with an approximate forward-motion geometry (timing only).
  Eigen::Matrix3d k;
  k << 707.0912, 0, 601.8873, 0, 707.0912, 183.1104, 0, 0, 1;
  const Eigen::Matrix3d f =
      FundamentalFromPoses(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(),
                           Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, -0.1), k, k);
  std::vector<std::pair<int, int>> pairs;
  int n_tri = 0;
  double tri_cpu = 0.0;
  const double tri_ms = TimeMs(
      [&] {
        n_tri = SearchForTriangulation(mo, orb.scale_levels(), FeatureView(ka, da), {},
                                       FeatureView(kb, db), {}, f, &pairs);
      },
      &tri_cpu);
  std::printf(
      "[timing] SearchForTriangulation kitti 0->1 (%zu x %zu): %d matches, wall %.2f ms, "
      "CPU %.2f ms\n",
      ka.size(), kb.size(), n_tri, tri_ms, tri_cpu);
  std::printf(
      "[timing] MatchForInitialization kitti 0->1 (%zu x %zu): %d matches, wall %.2f ms, "
      "CPU %.2f ms\n",
      ka.size(), kb.size(), n_init, init_ms, init_cpu);
  std::printf(
      "[timing] MatchBruteForce kitti 0->1 (%zu x %zu): %d matches, wall %.2f ms, CPU %.2f ms\n",
      ka.size(), kb.size(), n_bf, bf_ms, bf_cpu);
}

}  // namespace
}  // namespace evp::slam
