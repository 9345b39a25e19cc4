// 640x380 JPEG images at 30 Hz for 10 s over real UDP multicast, in a private network namespace:
// every image must arrive.
#include <gtest/gtest.h>

#include <condition_variable>
#include <thread>

#include "evp/camera/camera_node.h"
#include "evp/common/channels.h"
#include "support/netns.h"
#include "test_images.h"

namespace evp::camera {
namespace {

TEST(CameraMulticast, ThirtyHertzForTenSecondsWithZeroLoss) {
  EVP_REQUIRE_NETNS();
  test::TempDir dir;
  // Colour source images with texture: JPEGs of tens of KB, several UDP fragments each.
  test::WriteImages(dir / "imgs", 30, 1280, 760, 3, test::Zero6, ".jpg");
  CameraNodeOptions o;
  o.source.path = dir / "imgs";
  o.source.loop = true;
  o.image.colour = "bgr";
  o.image.jpeg_quality = 90;
  o.fps = 30;
  o.max_images = 300;
  o.transport.lcm_url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";

  transport::Bus rx_bus(o.transport);
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<int64_t> seqs;
  int64_t bytes = 0;
  rx_bus.Subscribe<evp::image_t>(
      channels::kImage,
      [&](const evp::image_t& m, const transport::RxInfo&) {
        std::lock_guard<std::mutex> l(mutex);
        EXPECT_EQ(m.width, 640);
        EXPECT_EQ(m.height, 380);
        EXPECT_EQ(m.compression, evp::image_t::COMPRESSION_JPEG);
        seqs.push_back(m.header.seq);
        bytes += m.size;
        cv.notify_all();
      },
      1000);
  const StopToken rx_stop;
  std::thread rx([&] { rx_bus.SpinUntil(rx_stop, 20); });

  transport::Bus tx_bus(o.transport);
  CameraNode node(o, &tx_bus, OpenImageSource(o.source));
  const int64_t t0 = MonotonicUs();
  EXPECT_EQ(node.Run(StopToken()), CameraNode::Result::kMaxImages);
  const double seconds = UsToSeconds(MonotonicUs() - t0);
  {
    std::unique_lock<std::mutex> l(mutex);
    cv.wait_for(l, std::chrono::seconds(3), [&] { return seqs.size() >= 300; });
  }
  rx_stop.RequestStop();
  rx.join();
  EXPECT_EQ(node.images_published(), 300);
  ASSERT_EQ(seqs.size(), 300u) << "lost " << 300 - static_cast<int>(seqs.size()) << " images";
  for (int i = 0; i < 300; ++i) EXPECT_EQ(seqs[i], i);
  EXPECT_NEAR(seconds, 10.0, 1.0);
  const double mean_kb = static_cast<double>(bytes) / 300 / 1024;
  EXPECT_GT(mean_kb, 20.0);  // really multi-fragment messages
  std::printf("30 Hz for %.2f s: 300/300 images, mean %.1f KB, rx counters ok=%lld\n", seconds,
              mean_kb, static_cast<long long>(rx_bus.counters().Get("rx.IMAGE.ok")));
  EXPECT_EQ(rx_bus.counters().SumPrefix("rx.IMAGE.rejected"), 0);
}

}  // namespace
}  // namespace evp::camera
