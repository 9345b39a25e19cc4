// Slam::SaveMap / Slam::LoadMap: a rendered flight is mapped (metric, with telemetry) and saved;
// a new system loads the file and is shown ground from early in that flight: it must relocalise
// by bag of words in the loaded map, in the saved world frame (no new initialisation or origin),
// close to the ground truth. Bad files must throw and leave the running map tracking.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "evp/slam/system/slam.h"
#include "rendered_flight.h"

namespace evp::slam {
namespace {

constexpr int kMappedFrames = 250;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/evp_map_io_" + std::to_string(::getpid()) + "_" + name;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteAll(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

SlamOptions TestOptions(const test::RenderedFlight& f) {
  SlamOptions o = f.Options();
  o.threading = "sync";
  o.loop.enabled = false;
  return o;
}

class MapIoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    flight_ = new test::RenderedFlight(test::RenderedFlight::Make(kMappedFrames));
    path_ = new std::string(TempPath("flight.evpmap"));
    Slam slam(TestOptions(*flight_));
    for (int i = 0; i < kMappedFrames; ++i) {
      ASSERT_TRUE(slam.AddTelemetry(flight_->TelemetryAt(i)));
      const TrackResult r = slam.TrackImage(flight_->images[i], flight_->utime_us[i]);
      if (r.pose_valid) first_pass_[i] = r.world_from_camera.translation();
    }
    ASSERT_EQ(slam.counters().Get("resets"), 0) << "the mapping flight reset";
    ASSERT_EQ(slam.Snapshot()->frame, WorldFrame::kWorldMetric);
    // The world origin is the root keyframe's camera (ENU from the attitude); scale-drift
    // corrections keep it there. The ground truth in the saved map's frame is
    // truth - truth(root) + root (root = 0 up to rounding).
    const auto kfs = slam.KeyFrameTrajectory();
    ASSERT_FALSE(kfs.empty());
    for (int i = 0; i < kMappedFrames; ++i) {
      if (flight_->utime_us[i] == kfs.front().utime_us) origin_in_truth_ = flight_->world_from_camera[i].translation();
    }
    root_in_map_ = kfs.front().world_from_camera.translation();
    keyframes_ = static_cast<int>(kfs.size());
    slam.SaveMap(*path_, "map_io_test flight");
    std::printf("mapped %d frames: %d keyframes, %d points, saved %zu bytes\n", kMappedFrames,
                keyframes_, static_cast<int>(slam.Snapshot()->points.size()),
                ReadAll(*path_).size());
  }
  static void TearDownTestSuite() {
    std::remove(path_->c_str());
    delete path_;
    delete flight_;
  }

  Eigen::Vector3d TruthInSlamWorld(int i) const {
    return flight_->world_from_camera[i].translation() - origin_in_truth_ + root_in_map_;
  }

  static test::RenderedFlight* flight_;
  static std::string* path_;
  static std::optional<Eigen::Vector3d> first_pass_[kMappedFrames];
  static Eigen::Vector3d origin_in_truth_;
  static Eigen::Vector3d root_in_map_;
  static int keyframes_;
};
test::RenderedFlight* MapIoTest::flight_ = nullptr;
std::string* MapIoTest::path_ = nullptr;
std::optional<Eigen::Vector3d> MapIoTest::first_pass_[kMappedFrames];
Eigen::Vector3d MapIoTest::origin_in_truth_ = Eigen::Vector3d::Zero();
Eigen::Vector3d MapIoTest::root_in_map_ = Eigen::Vector3d::Zero();
int MapIoTest::keyframes_ = 0;

TEST_F(MapIoTest, LoadedMapRelocalisesInTheSavedWorldFrame) {
  Slam slam(TestOptions(*flight_));
  EXPECT_FALSE(slam.map_loaded());
  const MapFileInfo info = slam.LoadMap(*path_);
  EXPECT_EQ(info.world_frame, static_cast<int32_t>(WorldFrame::kWorldMetric));
  EXPECT_EQ(info.description, "map_io_test flight");
  EXPECT_TRUE(slam.map_loaded());
  EXPECT_EQ(slam.reset_counter(), 1);
  auto snap = slam.Snapshot();
  EXPECT_EQ(snap->state, TrackingState::kLost);
  EXPECT_EQ(snap->frame, WorldFrame::kWorldMetric);
  EXPECT_EQ(static_cast<int>(snap->keyframes.size()), keyframes_);

  // Frames 20..39: ground about 34 m (23 s) before the end of the mapping flight, far outside
  // the most recent keyframes; later times, as on a second flight.
  const int from = 20, count = 20;
  int relocalized_at = -1, tracked = 0;
  double reloc_error_m = 1e9, max_error_m = 0, max_first_pass_error_m = 0;
  for (int k = 0; k < count; ++k) {
    const int i = from + k;
    Telemetry tel = flight_->TelemetryAt(i);
    tel.utime_us += 100000000;
    ASSERT_TRUE(slam.AddTelemetry(tel));
    const TrackResult r = slam.TrackImage(flight_->images[i], tel.utime_us);
    ASSERT_TRUE(r.accepted);
    EXPECT_FALSE(r.initialized_now);
    if (std::getenv("EVP_TEST_VERBOSE")) {
      std::printf("frame %d: %s %s tracked %d\n", i, ToString(r.state), r.method.c_str(),
                  r.tracked_features);
    }
    if (!r.pose_valid) continue;
    ++tracked;
    EXPECT_EQ(r.frame, WorldFrame::kWorldMetric);
    const double error = (r.world_from_camera.translation() - TruthInSlamWorld(i)).norm();
    max_error_m = std::max(max_error_m, error);
    if (first_pass_[i]) {
      max_first_pass_error_m =
          std::max(max_first_pass_error_m, (*first_pass_[i] - TruthInSlamWorld(i)).norm());
    }
    if (relocalized_at < 0) {
      EXPECT_EQ(r.state, TrackingState::kRelocalized);
      relocalized_at = k;
      reloc_error_m = error;
    }
  }
  std::printf("loaded map: relocalised at frame %d of %d, %.3f m from the truth; %d/%d tracked, "
              "max error %.3f m (first pass over the same frames: max %.3f m)\n",
              relocalized_at, count, reloc_error_m, tracked, count, max_error_m,
              max_first_pass_error_m);
  EXPECT_GE(relocalized_at, 0);
  EXPECT_LE(relocalized_at, 2);
  // Measured: 0.006 m at relocalisation, 0.018 m at most over the 20 frames (the first pass
  // over the same frames: 0.073 m at most).
  EXPECT_LT(reloc_error_m, 0.05);
  EXPECT_LT(max_error_m, 0.05);
  EXPECT_GE(tracked, count - 3);
  EXPECT_GE(slam.counters().Get("tracking.relocalizations.bow"), 1);
  EXPECT_EQ(slam.counters().Get("init.maps"), 0);
  EXPECT_EQ(slam.counters().Get("resets"), 0);
  EXPECT_EQ(slam.counters().Get("world.aligned"), 0);
  EXPECT_EQ(slam.counters().Get("world.scale_corrections"), 0);
  EXPECT_EQ(slam.reset_counter(), 2);  // the load, then the relocalisation
  EXPECT_TRUE(slam.map_loaded());
}

TEST_F(MapIoTest, LostFramesNeverDropALoadedMap) {
  SlamOptions o = TestOptions(*flight_);
  o.reset_after_lost_frames = 3;
  Slam slam(o);
  slam.LoadMap(*path_);
  const cv::Mat black = cv::Mat::zeros(flight_->images[0].size(), CV_8UC1);
  for (int k = 0; k < 6; ++k) {
    const TrackResult r = slam.TrackImage(black, 1000 + k);
    EXPECT_FALSE(r.pose_valid);
  }
  EXPECT_EQ(slam.counters().Get("resets"), 0);
  EXPECT_TRUE(slam.map_loaded());
  EXPECT_EQ(static_cast<int>(slam.Snapshot()->keyframes.size()), keyframes_);
  // Reset() ends the loaded state.
  slam.Reset();
  EXPECT_FALSE(slam.map_loaded());
  EXPECT_EQ(slam.Snapshot()->keyframes.size(), 0u);
}

TEST_F(MapIoTest, BadFilesThrowAndTheRunningMapKeepsTracking) {
  const std::string good = ReadAll(*path_);
  ASSERT_GT(good.size(), 1000u);
  const std::string truncated = TempPath("truncated.evpmap");
  WriteAll(truncated, good.substr(0, good.size() / 2));
  std::string flipped_bytes = good;
  flipped_bytes[flipped_bytes.size() / 2] ^= 0x5a;
  const std::string flipped = TempPath("flipped.evpmap");
  WriteAll(flipped, flipped_bytes);
  const std::string empty = TempPath("empty.evpmap");
  WriteAll(empty, "");

  Slam slam(TestOptions(*flight_));
  EXPECT_THROW(slam.SaveMap(TempPath("nothing.evpmap")), MapFileError);  // no map yet
  int i = 0;
  TrackResult r;
  for (; i < 60; ++i) {
    ASSERT_TRUE(slam.AddTelemetry(flight_->TelemetryAt(i)));
    r = slam.TrackImage(flight_->images[i], flight_->utime_us[i]);
  }
  ASSERT_TRUE(r.pose_valid);
  const int resets = slam.reset_counter();
  const int keyframes = r.num_keyframes;
  for (const std::string& bad : {truncated, flipped, empty, TempPath("missing.evpmap")}) {
    try {
      slam.LoadMap(bad);
      ADD_FAILURE() << "loaded " << bad;
    } catch (const MapFileError& e) {
      std::printf("%s\n", e.what());
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(slam.counters().Get("map.load_failed"), 4);
  EXPECT_FALSE(slam.map_loaded());
  EXPECT_EQ(slam.reset_counter(), resets);
  int tracked = 0;
  for (; i < 70; ++i) {
    ASSERT_TRUE(slam.AddTelemetry(flight_->TelemetryAt(i)));
    r = slam.TrackImage(flight_->images[i], flight_->utime_us[i]);
    tracked += r.state == TrackingState::kOk;
  }
  EXPECT_EQ(tracked, 10);
  EXPECT_GE(r.num_keyframes, keyframes);
  EXPECT_EQ(slam.reset_counter(), resets);
  for (const auto& p : {truncated, flipped, empty}) std::remove(p.c_str());
}

TEST_F(MapIoTest, AMapOfAnotherCameraIsRefused) {
  SlamOptions o = TestOptions(*flight_);
  o.camera.fx += 5;
  Slam slam(o);
  EXPECT_THROW(slam.LoadMap(*path_), MapFileError);
  EXPECT_FALSE(slam.map_loaded());
  EXPECT_EQ(slam.reset_counter(), 0);
}

TEST_F(MapIoTest, AsyncLoadRelocalises) {
  SlamOptions o = TestOptions(*flight_);
  o.threading = "async";
  Slam slam(o);
  slam.LoadMap(*path_);
  int relocalized_at = -1;
  for (int k = 0; k < 5 && relocalized_at < 0; ++k) {
    const int i = 100 + k;
    const TrackResult r = slam.TrackImage(flight_->images[i], flight_->utime_us[i]);
    if (r.pose_valid) {
      relocalized_at = k;
      const double error = (r.world_from_camera.translation() - TruthInSlamWorld(i)).norm();
      std::printf("async: relocalised at frame %d, %.3f m from the truth\n", k, error);
      EXPECT_LT(error, 0.10);  // measured 0.049 m (frame 100; the map itself is off there)
    }
  }
  slam.WaitForMapping();
  EXPECT_GE(relocalized_at, 0);
  EXPECT_LE(relocalized_at, 2);
}

}  // namespace
}  // namespace evp::slam
