#include "evp/camera/camera_node.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <thread>

#include "evp/common/channels.h"
#include "evp/node_status_t.hpp"
#include "test_images.h"

namespace evp::camera {
namespace {

using namespace std::chrono_literals;

CameraNodeOptions MemqOptions(const std::string& folder) {
  CameraNodeOptions o;
  o.source.path = folder;
  o.transport.lcm_url = "memq://";
  return o;
}

/// Collects what arrives on IMAGE and STATUS (callbacks run on the node's spin thread).
struct Collector {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<evp::image_t> images;
  std::vector<evp::node_status_t> statuses;

  void Attach(transport::Bus* bus) {
    bus->Subscribe<evp::image_t>(
        channels::kImage,
        [this](const evp::image_t& m, const transport::RxInfo&) {
          std::lock_guard<std::mutex> l(mutex);
          images.push_back(m);
          cv.notify_all();
        },
        100000);
    bus->Subscribe<evp::node_status_t>(
        channels::kStatus,
        [this](const evp::node_status_t& m, const transport::RxInfo&) {
          std::lock_guard<std::mutex> l(mutex);
          statuses.push_back(m);
          cv.notify_all();
        },
        1000);
  }
  template <class Pred>
  bool WaitFor(Pred pred, std::chrono::milliseconds timeout = 5000ms) {
    std::unique_lock<std::mutex> l(mutex);
    return cv.wait_for(l, timeout, [&] { return pred(); });
  }
  // The ack for `id` in the STATUS messages seen so far, if any.
  std::optional<evp::cmd_ack_t> Ack(int64_t id) {
    for (const auto& s : statuses) {
      for (const auto& a : s.acks) {
        if (a.command_id == id) return a;
      }
    }
    return std::nullopt;
  }
};

TEST(CameraNode, PublishesEveryGoodImageAndCountsSkips) {
  test::TempDir dir;
  test::MakeTum(dir.path(), 20);
  for (int bad : {3, 11}) {
    // Corrupt two listed files.
    int i = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir / "rgb")) {
      if (i++ == bad) test::WriteText(e.path(), "garbage");
    }
  }
  CameraNodeOptions o = MemqOptions(dir.path());
  o.fps = 0;
  o.frame_id = "down_cam";
  transport::Bus bus(o.transport);
  Collector c;
  c.Attach(&bus);
  CameraNode node(o, &bus, OpenImageSource(o.source));
  EXPECT_EQ(node.Run(StopToken()), CameraNode::Result::kEnd);
  // The spin thread has stopped: drain what memq still holds on this thread.
  while (bus.HandleFor(0) > 0) {
  }
  EXPECT_EQ(node.images_published(), 18);
  EXPECT_EQ(node.counters().Get("source.skipped"), 2);
  ASSERT_EQ(c.images.size(), 18u);
  for (std::size_t i = 0; i < c.images.size(); ++i) {
    const evp::image_t& m = c.images[i];
    EXPECT_EQ(m.header.seq, static_cast<int64_t>(i));
    EXPECT_EQ(m.header.frame_id, "down_cam");
    EXPECT_EQ(m.width, 640);
    EXPECT_EQ(m.height, 380);
    EXPECT_EQ(m.pixel_format, evp::image_t::PIXEL_GRAY8);
    EXPECT_EQ(m.compression, evp::image_t::COMPRESSION_JPEG);
    EXPECT_EQ(m.size, static_cast<int32_t>(m.data.size()));
    if (i > 0) EXPECT_GE(m.header.utime, c.images[i - 1].header.utime);
  }
  EXPECT_NEAR(static_cast<double>(c.images[0].header.utime), static_cast<double>(WallTimeUs()), 10e6);
}

TEST(CameraNode, SourceTimestampsKeepDatasetIntervals) {
  test::TempDir dir;
  test::MakeKitti(dir.path(), 5);
  CameraNodeOptions o = MemqOptions(dir.path());
  o.fps = 0;
  o.timestamps = "source";
  transport::Bus bus(o.transport);
  Collector c;
  c.Attach(&bus);
  CameraNode node(o, &bus, OpenImageSource(o.source));
  node.Run(StopToken());
  while (bus.HandleFor(0) > 0) {
  }
  ASSERT_EQ(c.images.size(), 5u);
  for (int i = 1; i < 5; ++i) EXPECT_EQ(c.images[i].header.utime - c.images[i - 1].header.utime, 100000);
}

TEST(CameraNode, ConfigureFromMissionCmdIsAppliedAndAcknowledged) {
  test::TempDir dir;
  test::MakeKitti(dir.path(), 10);
  CameraNodeOptions o = MemqOptions(dir.path());
  o.source.loop = true;
  o.fps = 100;
  o.status_period_s = 0.2;
  transport::Bus bus(o.transport);
  Collector c;
  c.Attach(&bus);
  CameraNode node(o, &bus, OpenImageSource(o.source));
  const StopToken stop;
  std::thread runner([&] { node.Run(stop); });
  ASSERT_TRUE(c.WaitFor([&] { return c.images.size() >= 3; }));

  evp::mission_cmd_t cmd{};
  cmd.header.utime = WallTimeUs();
  cmd.command_id = 41;
  cmd.type = evp::mission_cmd_t::TYPE_CONFIGURE;
  cmd.has_camera = true;
  cmd.camera.width = 320;
  cmd.camera.height = 200;
  cmd.camera.fps = 50;
  cmd.camera.colour_space = evp::image_t::PIXEL_BGR8;
  cmd.camera.compression = evp::image_t::COMPRESSION_RAW;
  cmd.camera.jpeg_quality = 70;
  ASSERT_TRUE(bus.Publish(channels::kMissionCmd, cmd));
  ASSERT_TRUE(c.WaitFor([&] { return c.Ack(41).has_value(); })) << "no ack for command 41";
  EXPECT_TRUE(c.Ack(41)->accepted) << c.Ack(41)->reason;
  ASSERT_TRUE(c.WaitFor([&] { return !c.images.empty() && c.images.back().width == 320; }));
  {
    std::lock_guard<std::mutex> l(c.mutex);
    const evp::image_t& m = c.images.back();
    EXPECT_EQ(m.height, 200);
    EXPECT_EQ(m.pixel_format, evp::image_t::PIXEL_BGR8);
    EXPECT_EQ(m.compression, evp::image_t::COMPRESSION_RAW);
    EXPECT_EQ(m.row_stride, 960);
  }
  EXPECT_EQ(node.fps(), 50.0);
  EXPECT_EQ(node.image_options().jpeg_quality, 70);

  // An invalid command is refused with a reason and changes nothing.
  cmd.header.utime = WallTimeUs();
  cmd.command_id = 42;
  cmd.camera.width = 320;
  cmd.camera.height = 0;
  ASSERT_TRUE(bus.Publish(channels::kMissionCmd, cmd));
  ASSERT_TRUE(c.WaitFor([&] { return c.Ack(42).has_value(); }));
  EXPECT_FALSE(c.Ack(42)->accepted);
  EXPECT_NE(c.Ack(42)->reason.find("width and height"), std::string::npos) << c.Ack(42)->reason;
  cmd.command_id = 43;
  cmd.camera.height = 200;
  cmd.camera.jpeg_quality = 101;
  cmd.header.utime = WallTimeUs();
  ASSERT_TRUE(bus.Publish(channels::kMissionCmd, cmd));
  ASSERT_TRUE(c.WaitFor([&] { return c.Ack(43).has_value(); }));
  EXPECT_FALSE(c.Ack(43)->accepted);
  EXPECT_EQ(node.image_options().width, 320);
  EXPECT_EQ(node.counters().Get("configure.refused"), 2);

  // Back to gray JPEG, fps unchanged (0 keeps it).
  cmd.command_id = 44;
  cmd.header.utime = WallTimeUs();
  cmd.camera.width = 0;
  cmd.camera.height = 0;
  cmd.camera.fps = 0;
  cmd.camera.colour_space = evp::image_t::PIXEL_GRAY8;
  cmd.camera.compression = evp::image_t::COMPRESSION_JPEG;
  cmd.camera.jpeg_quality = 0;
  ASSERT_TRUE(bus.Publish(channels::kMissionCmd, cmd));
  ASSERT_TRUE(c.WaitFor([&] {
    return !c.images.empty() && c.images.back().compression == evp::image_t::COMPRESSION_JPEG;
  }));
  EXPECT_TRUE(c.Ack(44)->accepted);
  EXPECT_EQ(node.fps(), 50.0);
  EXPECT_EQ(c.images.back().width, 320);
  stop.RequestStop();
  runner.join();
}

TEST(CameraNode, ApplyCameraConfigRules) {
  ImageOptions img;
  double fps = 30;
  evp::camera_config_t c{};
  c.compression = evp::image_t::COMPRESSION_JPEG;
  EXPECT_FALSE(ApplyCameraConfig(c, &img, &fps).has_value());  // all zero: nothing changes
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(fps, 30);
  c.fps = -1;
  EXPECT_TRUE(ApplyCameraConfig(c, &img, &fps).has_value());
  c.fps = 0;
  c.colour_space = 9;
  EXPECT_TRUE(ApplyCameraConfig(c, &img, &fps).has_value());
  c.colour_space = evp::image_t::PIXEL_RGB8;  // RGB with JPEG is refused
  EXPECT_TRUE(ApplyCameraConfig(c, &img, &fps).has_value());
  c.compression = 5;
  c.colour_space = 0;
  EXPECT_TRUE(ApplyCameraConfig(c, &img, &fps).has_value());
  EXPECT_EQ(img.colour, "gray");
}

TEST(CameraNode, StopsPromptlyWhenAsked) {
  test::TempDir dir;
  test::MakeKitti(dir.path(), 3);
  CameraNodeOptions o = MemqOptions(dir.path());
  o.source.loop = true;
  o.fps = 2;  // long waits between frames
  transport::Bus bus(o.transport);
  CameraNode node(o, &bus, OpenImageSource(o.source));
  const StopToken stop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(300ms);
    stop.RequestStop();
  });
  const int64_t t0 = MonotonicUs();
  EXPECT_EQ(node.Run(stop), CameraNode::Result::kStopped);
  EXPECT_LT(MonotonicUs() - t0, 1500000);
  stopper.join();
}

}  // namespace
}  // namespace evp::camera
