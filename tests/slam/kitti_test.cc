// The whole system on 160 real frames of KITTI 07 (../shared/data/kitti07): initialisation,
// tracking rate, ATE after Sim(3) alignment, tracking time. Skips when the data is absent.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/stat.h>

#include "ate_util.h"
#include "evp/slam/system/settings.h"
#include "evp/slam/system/slam.h"

namespace evp::slam {
namespace {

std::string KittiDir() {
  const char* env = std::getenv("EVP_SHARED_DATA");
  const std::string dir = std::string(env ? env : "../shared/data") + "/kitti07";
  struct stat st;
  return ::stat((dir + "/times.txt").c_str(), &st) == 0 ? dir : "";
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}
double P95(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[static_cast<std::size_t>(0.95 * (v.size() - 1))];
}

TEST(Kitti07, InitTrackAteAndTime) {
  const std::string dir = KittiDir();
  if (dir.empty()) GTEST_SKIP() << "kitti07 not found (EVP_SHARED_DATA)";
  std::vector<double> times;
  {
    std::ifstream in(dir + "/times.txt");
    double t;
    while (in >> t) times.push_back(t);
  }
  std::vector<Eigen::Vector3d> gt;
  {
    std::ifstream in(dir + "/poses.txt");
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      double m[12];
      for (double& x : m) ss >> x;
      gt.emplace_back(m[3], m[7], m[11]);
    }
  }
  ASSERT_EQ(times.size(), gt.size());
  SlamOptions o;
  LoadKittiCalib(dir + "/calib.txt", &o.camera);
  o.camera.width = 1226;
  o.camera.height = 370;
  o.orb.num_features = 2000;
  o.orb.scale_factor = 1.2;
  o.orb.num_levels = 8;
  Slam slam(o);
  int init = -1, tracked_after = 0, after = 0;
  std::vector<double> ms;
  for (std::size_t i = 0; i < times.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "/image_0/%06zu.png", i);
    const cv::Mat img = cv::imread(dir + name, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << name;
    const TrackResult r = slam.TrackImage(img, static_cast<int64_t>(times[i] * 1e6 + 0.5));
    ASSERT_TRUE(r.accepted) << r.reject_reason;
    if (r.initialized_now && init < 0) init = static_cast<int>(i);
    if (init >= 0 && static_cast<int>(i) > init) {
      ++after;
      tracked_after += r.pose_valid;
      ms.push_back(r.timings.extract_ms + r.timings.track_ms);
    }
  }
  const auto traj = slam.Trajectory();
  std::vector<Eigen::Vector3d> est, truth;
  for (const auto& e : traj) {
    const auto it = std::min_element(times.begin(), times.end(), [&](double a, double b) {
      return std::abs(a * 1e6 - e.utime_us) < std::abs(b * 1e6 - e.utime_us);
    });
    est.push_back(e.world_from_camera.translation());
    truth.push_back(gt[it - times.begin()]);
  }
  ASSERT_GE(est.size(), 3u);
  const auto ate = test::AteSim3(est, truth);
  const double length = test::PathLength(gt);
  const double tracked_pct = after ? 100.0 * tracked_after / after : 0;
  std::printf("KITTI07: init frame %d, tracked %d/%d after init (%.1f%%), %zu poses, ATE %.3f m "
              "(%.3f%% of %.1f m, scale %.3f), track ms median %.1f p95 %.1f, %d keyframes, %d "
              "resets\n",
              init, tracked_after, after, tracked_pct, est.size(), ate.rmse_m,
              100 * ate.rmse_m / length, length, ate.scale, Median(ms), P95(ms),
              static_cast<int>(slam.Snapshot()->keyframes.size()), slam.reset_counter());
  ASSERT_GE(init, 0);
  EXPECT_LE(init, 20);
  EXPECT_GE(tracked_pct, 95.0);
  // Regression bound, NOT the goal: issue 3 asks for ATE <= 0.4 % of the distance (ORB-SLAM2:
  // about 0.3 %); this build reaches 0.82 % (0.742 m of 90.6 m), so the goal is open and this
  // bound only catches the estimate getting worse. Tracking time is measured by the benchmark
  // (bench/), not asserted here: a loaded CI machine must not fail a correctness test.
  EXPECT_LE(ate.rmse_m, 0.010 * length);
}

}  // namespace
}  // namespace evp::slam
