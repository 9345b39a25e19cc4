// evp-slam's node over memq://: one POSE per image, metric poses with telemetry, bad images
// counted, mission commands acknowledged, maps saved and loaded by command and option.
#include "evp/slam_node/slam_node.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>
#include <unistd.h>

#include "evp/node_status_t.hpp"
#include "evp/render/renderer.h"
#include "evp/slam_node/image_decode.h"

namespace evp::slam_node {
namespace {

// Collects what the node publishes; callbacks run on the node's LCM thread.
struct Sink {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<evp::pose_t> poses;
  std::vector<evp::node_status_t> statuses;

  bool WaitPoses(std::size_t n) {
    std::unique_lock<std::mutex> lock(mutex);
    return cv.wait_for(lock, std::chrono::seconds(30), [&] { return poses.size() >= n; });
  }
  bool WaitAck(int64_t id, evp::cmd_ack_t* out) {
    std::unique_lock<std::mutex> lock(mutex);
    return cv.wait_for(lock, std::chrono::seconds(10), [&] {
      for (const auto& s : statuses) {
        for (const auto& a : s.acks) {
          if (a.command_id == id) {
            *out = a;
            return true;
          }
        }
      }
      return false;
    });
  }
};

class SlamNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    transport::TransportOptions t;
    t.lcm_url = "memq://";
    bus_ = std::make_unique<transport::Bus>(t);
    render::GroundOptions ground;  // procedural texture: no files needed
    ground.metres_per_px = 0.02;   // finer than the camera's 2.4 cm/px at 10 m
    ground.procedural.size_px = 3072;
    ground.border = "reflect";
    render::RenderOptions ro;
    ro.noise_sigma = 1.0;
    renderer_ = std::make_unique<render::Renderer>(render::GroundTexture::Load(ground), ro);
    slam_options_.camera.width = ro.camera.width;
    slam_options_.camera.height = ro.camera.height;
    slam_options_.camera.fx = ro.camera.fx;
    slam_options_.camera.fy = ro.camera.fy;
    slam_options_.camera.cx = ro.camera.cx;
    slam_options_.camera.cy = ro.camera.cy;
    slam_options_.threading = "sync";
    options_.threading = "sync";
    options_.image_queue_capacity = 64;
    options_.status_period_s = 0.2;
    bus_->Subscribe<evp::pose_t>(channels::kPose, [this](const evp::pose_t& p, const transport::RxInfo&) {
      std::lock_guard<std::mutex> lock(sink_.mutex);
      sink_.poses.push_back(p);
      sink_.cv.notify_all();
    });
    bus_->Subscribe<evp::node_status_t>(
        channels::kStatus, [this](const evp::node_status_t& s, const transport::RxInfo&) {
          std::lock_guard<std::mutex> lock(sink_.mutex);
          sink_.statuses.push_back(s);
          sink_.cv.notify_all();
        });
  }

  void StartNode() {
    node_ = std::make_unique<SlamNode>(options_, slam_options_, bus_.get());
    thread_ = std::thread([this] { node_->Run(stop_); });
  }

  void TearDown() override {
    stop_.RequestStop();
    if (thread_.joinable()) thread_.join();
  }

  // Camera 10 m above the ground, level, moving east at 2 m/s; frame i at 30 fps.
  Eigen::Isometry3d CameraPose(int i) const {
    Eigen::Matrix3d body_from_camera;
    body_from_camera << 0, -1, 0, -1, 0, 0, 0, 0, -1;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = body_from_camera;
    pose.translation() = Eigen::Vector3d(2.0 * i / 30.0, 0.0, 10.0);
    return pose;
  }

  int64_t Utime(int i) const { return 1'000'000'000 + i * 33'333; }

  // Telemetry and the JPEG image of sequence number / time index `i`, the camera at the pose of
  // frame `pose_index` (default: `i`).
  void PublishFrame(int i, int pose_index = -1) {
    if (pose_index < 0) pose_index = i;
    evp::telemetry_t t{};
    t.header.seq = i;
    t.header.utime = Utime(i);
    t.header.frame_id = "body";
    t.attitude_wxyz[0] = 1.0;
    t.range_valid = true;
    t.range_m = 10.0;
    t.baro_altitude_m = 10.0;
    bus_->Publish(channels::kTelemetry, t);
    render::RenderRequest req;
    req.world_from_camera = CameraPose(pose_index);
    req.frame_index = static_cast<uint64_t>(pose_index);
    const cv::Mat img = renderer_->Render(req);
    std::vector<uchar> jpeg;
    cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 90});
    evp::image_t m{};
    m.header.seq = i;
    m.header.utime = Utime(i);
    m.header.frame_id = "camera";
    m.width = img.cols;
    m.height = img.rows;
    m.pixel_format = evp::image_t::PIXEL_GRAY8;
    m.compression = evp::image_t::COMPRESSION_JPEG;
    m.data.assign(jpeg.begin(), jpeg.end());
    m.size = static_cast<int32_t>(m.data.size());
    bus_->Publish(channels::kImage, m);
  }

  std::unique_ptr<transport::Bus> bus_;
  std::unique_ptr<render::Renderer> renderer_;
  slam::SlamOptions slam_options_;
  SlamNodeOptions options_;
  std::unique_ptr<SlamNode> node_;
  std::thread thread_;
  StopToken stop_;
  Sink sink_;
};

TEST_F(SlamNodeTest, OnePosePerImageMetricWithTelemetry) {
  StartNode();
  const int n = 150;
  for (int i = 0; i < n; ++i) {
    PublishFrame(i);
    ASSERT_TRUE(sink_.WaitPoses(static_cast<std::size_t>(i + 1))) << "no pose for image " << i;
  }
  std::lock_guard<std::mutex> lock(sink_.mutex);
  ASSERT_EQ(sink_.poses.size(), static_cast<std::size_t>(n));
  int ok = 0;
  double worst_m = 0.0;
  for (int i = 0; i < n; ++i) {
    const evp::pose_t& p = sink_.poses[i];
    EXPECT_EQ(p.image_seq, i);
    EXPECT_EQ(p.header.utime, Utime(i));
    if (p.tracking_state != evp::pose_t::STATE_OK) continue;
    ++ok;
    EXPECT_EQ(p.frame_convention, evp::pose_t::FRAME_WORLD_METRIC);
    // World origin at the first keyframe's camera: compare displacements with the truth.
    const Eigen::Vector3d est(p.position_m[0], p.position_m[1], p.position_m[2]);
    const Eigen::Vector3d truth = CameraPose(i).translation() - CameraPose(0).translation();
    worst_m = std::max(worst_m, (est - truth).norm());
  }
  std::string states;
  for (const auto& p : sink_.poses) states += std::to_string(p.tracking_state);
  EXPECT_GE(ok, n - 20) << "tracked " << ok << " of " << n << ", states " << states;
  // The first keyframe may be a frame or two after 0; 2 m/s * 0.1 s allows for it.
  EXPECT_LT(worst_m, 0.4) << "worst position error " << worst_m << " m";
}

TEST_F(SlamNodeTest, CorruptImagesAreCountedNotFatal) {
  StartNode();
  evp::image_t bad{};
  bad.header.seq = 0;
  bad.header.utime = Utime(0);
  bad.width = 640;
  bad.height = 380;
  bad.pixel_format = evp::image_t::PIXEL_GRAY8;
  bad.compression = evp::image_t::COMPRESSION_JPEG;
  bad.data.assign(5000, 0x55);  // not a JPEG stream
  bad.size = 5000;
  bus_->Publish(channels::kImage, bad);
  PublishFrame(1);
  ASSERT_TRUE(sink_.WaitPoses(1));
  EXPECT_EQ(sink_.poses[0].image_seq, 1);  // the corrupt image made no pose
  for (int i = 0; i < 100 && node_->counters().Get("images_rejected.corrupt_jpeg") == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(node_->counters().Get("images_rejected.corrupt_jpeg"), 1);
}

TEST_F(SlamNodeTest, CommandsAreAcknowledged) {
  StartNode();
  evp::mission_cmd_t bad{};
  bad.header.utime = 1;
  bad.command_id = 7;
  bad.type = evp::mission_cmd_t::TYPE_CONFIGURE;
  bad.has_slam = true;
  bad.slam.num_features = 0;  // out of range
  bad.slam.pyramid_levels = 8;
  bad.slam.scale_factor = 1.2;
  bus_->Publish(channels::kMissionCmd, bad);
  evp::cmd_ack_t ack;
  ASSERT_TRUE(sink_.WaitAck(7, &ack));
  EXPECT_FALSE(ack.accepted);
  EXPECT_FALSE(ack.reason.empty());

  evp::mission_cmd_t off{};
  off.header.utime = 2;
  off.command_id = 8;
  off.type = evp::mission_cmd_t::TYPE_DISABLE_ESTIMATION;
  bus_->Publish(channels::kMissionCmd, off);
  ASSERT_TRUE(sink_.WaitAck(8, &ack));
  EXPECT_TRUE(ack.accepted);
  PublishFrame(0);
  ASSERT_TRUE(sink_.WaitPoses(1));
  EXPECT_EQ(sink_.poses[0].tracking_state, evp::pose_t::STATE_DISABLED);
}

evp::mission_cmd_t MapCommand(int64_t id, int8_t type, const std::string& path) {
  evp::mission_cmd_t c{};
  c.header.utime = id;
  c.command_id = id;
  c.type = type;
  c.map_path = path;
  return c;
}

TEST_F(SlamNodeTest, SavesAndLoadsMapsByCommandAndKeepsTheMapOnFailures) {
  const std::string dir = ::testing::TempDir() + "/evp_slam_node_maps_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/node.evpmap";
  StartNode();
  const int mapped = 60;
  for (int i = 0; i < mapped; ++i) {
    PublishFrame(i);
    ASSERT_TRUE(sink_.WaitPoses(static_cast<std::size_t>(i + 1)));
  }
  evp::cmd_ack_t ack;
  bus_->Publish(channels::kMissionCmd, MapCommand(20, evp::mission_cmd_t::TYPE_SAVE_MAP, path));
  ASSERT_TRUE(sink_.WaitAck(20, &ack));
  EXPECT_TRUE(ack.accepted) << ack.reason;
  EXPECT_TRUE(std::filesystem::exists(path));
  // Refused, counted, the running map kept: an empty path, a missing file, a directory.
  bus_->Publish(channels::kMissionCmd, MapCommand(21, evp::mission_cmd_t::TYPE_SAVE_MAP, ""));
  ASSERT_TRUE(sink_.WaitAck(21, &ack));
  EXPECT_FALSE(ack.accepted);
  bus_->Publish(channels::kMissionCmd,
                MapCommand(22, evp::mission_cmd_t::TYPE_LOAD_MAP, dir + "/missing.evpmap"));
  ASSERT_TRUE(sink_.WaitAck(22, &ack));
  EXPECT_FALSE(ack.accepted);
  EXPECT_NE(ack.reason.find("missing.evpmap"), std::string::npos) << ack.reason;
  bus_->Publish(channels::kMissionCmd, MapCommand(23, evp::mission_cmd_t::TYPE_LOAD_MAP, dir));
  ASSERT_TRUE(sink_.WaitAck(23, &ack));
  EXPECT_FALSE(ack.accepted);
  EXPECT_EQ(node_->counters().Get("map_saved"), 1);
  EXPECT_EQ(node_->counters().Get("map_save_failed"), 1);
  EXPECT_EQ(node_->counters().Get("map_load_failed"), 2);
  int32_t counter = 0;
  {
    std::lock_guard<std::mutex> lock(sink_.mutex);
    counter = sink_.poses.back().reset_counter;
  }
  for (int i = mapped; i < mapped + 5; ++i) {
    PublishFrame(i);
    ASSERT_TRUE(sink_.WaitPoses(static_cast<std::size_t>(i + 1)));
  }
  {
    std::lock_guard<std::mutex> lock(sink_.mutex);
    for (int i = mapped; i < mapped + 5; ++i) {
      EXPECT_EQ(sink_.poses[i].tracking_state, evp::pose_t::STATE_OK) << i;
      EXPECT_EQ(sink_.poses[i].reset_counter, counter) << i;
    }
  }
  // LOAD_MAP of the saved file (twice: a retransmission is answered, not loaded again), then
  // ground from the start of the flight: relocalised in the saved world frame.
  bus_->Publish(channels::kMissionCmd, MapCommand(24, evp::mission_cmd_t::TYPE_LOAD_MAP, path));
  ASSERT_TRUE(sink_.WaitAck(24, &ack));
  EXPECT_TRUE(ack.accepted) << ack.reason;
  bus_->Publish(channels::kMissionCmd, MapCommand(24, evp::mission_cmd_t::TYPE_LOAD_MAP, path));
  for (int k = 0; k < 100 && node_->counters().Get("map_loaded") == 0; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const int first = mapped + 5;
  for (int k = 0; k < 10; ++k) {
    PublishFrame(first + k, 10 + k);  // the ground of frames 10..19 at later times
    ASSERT_TRUE(sink_.WaitPoses(static_cast<std::size_t>(first + k + 1)));
  }
  EXPECT_EQ(node_->counters().Get("map_loaded"), 1);
  std::lock_guard<std::mutex> lock(sink_.mutex);
  int relocalized_at = -1;
  double worst_m = 0;
  for (int k = 0; k < 10; ++k) {
    const evp::pose_t& p = sink_.poses[first + k];
    EXPECT_GT(p.reset_counter, counter);
    if (p.tracking_state == evp::pose_t::STATE_LOST) continue;
    if (relocalized_at < 0) relocalized_at = k;
    EXPECT_EQ(p.frame_convention, evp::pose_t::FRAME_WORLD_METRIC);
    const Eigen::Vector3d est(p.position_m[0], p.position_m[1], p.position_m[2]);
    const Eigen::Vector3d truth = CameraPose(10 + k).translation() - CameraPose(0).translation();
    worst_m = std::max(worst_m, (est - truth).norm());
  }
  std::printf("LOAD_MAP: relocalised at image %d, worst position error %.3f m\n", relocalized_at,
              worst_m);
  EXPECT_GE(relocalized_at, 0);
  EXPECT_LE(relocalized_at, 2);
  // Measured 0.058 m (the origin is the first keyframe's camera, which may be a frame after 0).
  EXPECT_LT(worst_m, 0.15);
  std::filesystem::remove_all(dir);
}

TEST_F(SlamNodeTest, AMissingStartUpMapIsCountedAndANewMapIsBuilt) {
  options_.load_map_path = ::testing::TempDir() + "/evp_no_such_map.evpmap";
  StartNode();
  EXPECT_EQ(node_->counters().Get("map_load_failed"), 1);
  for (int i = 0; i < 30; ++i) {
    PublishFrame(i);
    ASSERT_TRUE(sink_.WaitPoses(static_cast<std::size_t>(i + 1)));
  }
  std::lock_guard<std::mutex> lock(sink_.mutex);
  EXPECT_EQ(sink_.poses.back().tracking_state, evp::pose_t::STATE_OK);
}

TEST(ImageDecode, RawStrideAndBadPayloads) {
  evp::image_t m{};
  m.width = 3;
  m.height = 2;
  m.row_stride = 4;
  m.pixel_format = evp::image_t::PIXEL_GRAY8;
  m.compression = evp::image_t::COMPRESSION_RAW;
  m.data = {1, 2, 3, 0, 4, 5, 6, 0};
  m.size = 8;
  std::string why;
  const cv::Mat img = DecodeImageMessage(m, &why);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.at<uint8_t>(1, 2), 6);
  m.compression = evp::image_t::COMPRESSION_JPEG;
  EXPECT_TRUE(DecodeImageMessage(m, &why).empty());
  EXPECT_EQ(why, "corrupt_jpeg");
}

// A restarted evp-slam must not reuse the reset counters of the process before it: the base is
// the start time in seconds since 2020, so each restart (a second or more later) starts higher,
// and the drone sees the jump even in MAVLink's 8-bit field unless it lands exactly on a multiple
// of 256 s plus the same number of resets.
TEST(ResetCounter, BaseIsStartTimeSince2020OrZero) {
  SlamNodeOptions options;
  options.reset_counter_base = "start_time";
  constexpr int64_t k2020_us = int64_t{1577836800} * 1000000;
  EXPECT_EQ(ResetCounterBase(options, k2020_us), 0);
  EXPECT_EQ(ResetCounterBase(options, k2020_us + 61'500'000), 61);  // whole seconds
  const int32_t before = ResetCounterBase(options, k2020_us + int64_t{220'000'000} * 1'000'000);
  const int32_t after = ResetCounterBase(options, k2020_us + int64_t{220'000'001} * 1'000'000);
  EXPECT_EQ(after, before + 1);
  EXPECT_EQ(ResetCounterBase(options, 0), 0);  // a clock before 2020 clamps, never negative
  // Headroom: far in the future the base saturates at 2^30, leaving 2^30 resets in the int32.
  EXPECT_EQ(ResetCounterBase(options, k2020_us + (int64_t{1} << 62)), int32_t{1} << 30);
  options.reset_counter_base = "zero";
  EXPECT_EQ(ResetCounterBase(options, k2020_us + 5'000'000), 0);
  options.reset_counter_base = "boot";
  EXPECT_THROW(options.Check(), ConfigError);
}

}  // namespace
}  // namespace evp::slam_node
