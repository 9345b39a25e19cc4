// The simulated camera: frame grid in simulation time, interpolation, skipping when behind.
#include "evp/camera/ground_truth_camera.h"

#include <gtest/gtest.h>

#include <thread>

namespace evp::camera {
namespace {

Eigen::Isometry3d Downward(double x, double y, double z) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  p.linear() = r;
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

GroundTruthCameraOptions Options() {
  GroundTruthCameraOptions o;
  o.ground.width_m = 100.0;  // procedural texture (no image_path)
  o.render.noise_sigma = 0.0;
  o.gain_walk_sigma = 0.0;
  o.wait_timeout_s = 0.2;
  return o;
}

TEST(PoseFeed, InterpolatesAndRejectsOldSamples) {
  PoseFeed feed;
  EXPECT_FALSE(feed.At(0).has_value());
  EXPECT_TRUE(feed.Push(1000, Downward(0, 0, 10)));
  EXPECT_TRUE(feed.Push(2000, Downward(1, 0, 10)));
  EXPECT_FALSE(feed.Push(1500, Downward(5, 5, 5)));  // time going backwards
  EXPECT_NEAR(feed.At(1500)->translation().x(), 0.5, 1e-12);
  EXPECT_NEAR(feed.At(5000)->translation().x(), 1.0, 1e-12);  // clamped
}

TEST(GroundTruthCamera, FramesOnTheGridOfSimulationTime) {
  auto feed = std::make_shared<PoseFeed>();
  GroundTruthCamera source(Options(), feed);
  // The simulator publishes at 200 Hz; the camera runs at 30 Hz of simulation time.
  std::thread sim([&] {
    for (int i = 0; i <= 200; ++i) {
      feed->Push(10'000'000 + i * 5000, Downward(0.01 * i, 0, 10));
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  SourceFrame f;
  std::string why;
  std::vector<int64_t> times;
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(source.Next(&f, &why), SourceStatus::kOk) << why;
    EXPECT_EQ(f.image.cols, 640);
    EXPECT_EQ(f.image.rows, 380);
    times.push_back(f.utime);
  }
  sim.join();
  for (std::size_t k = 1; k < times.size(); ++k) {
    // On the 30 Hz grid (33333 us), increasing; skipping ahead is allowed when behind.
    EXPECT_GT(times[k], times[k - 1]);
    EXPECT_EQ((times[k] - times[0]) % 33333, 0) << k;
  }
}

TEST(GroundTruthCamera, ClosedFeedEndsAndSilenceIsASkip) {
  auto feed = std::make_shared<PoseFeed>();
  GroundTruthCamera source(Options(), feed);
  SourceFrame f;
  std::string why;
  EXPECT_EQ(source.Next(&f, &why), SourceStatus::kSkip);
  EXPECT_FALSE(why.empty());
  feed->Close();
  EXPECT_EQ(source.Next(&f, &why), SourceStatus::kEnd);
}

TEST(GroundTruthCamera, BadOptionsAreConfigErrors) {
  GroundTruthCameraOptions o = Options();
  o.fps = 0;
  EXPECT_THROW(GroundTruthCamera(o, std::make_shared<PoseFeed>()), ConfigError);
  o = Options();
  o.exposure_s = 0.5;
  EXPECT_THROW(GroundTruthCamera(o, std::make_shared<PoseFeed>()), ConfigError);
}

}  // namespace
}  // namespace evp::camera
