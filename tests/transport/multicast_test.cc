// UDP multicast on loopback inside a private network namespace.
#include <gtest/gtest.h>

#include <thread>

#include "evp/transport/bus.h"
#include "support/netns.h"

namespace evp::transport {
namespace {

TEST(Multicast, LargeImageMessagesArriveWhole) {
  EVP_REQUIRE_NETNS();
  TransportOptions o;
  o.lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  Bus rx(o);
  Bus tx(o);
  int received = 0;
  std::size_t bytes = 0;
  rx.Subscribe<evp::image_t>(channels::kImage, [&](const evp::image_t& img, const RxInfo&) {
    ++received;
    bytes = img.data.size();
  });
  // A raw 640x380 gray image (243 KB, above the default 208 KB socket buffer).
  evp::image_t img{};
  img.width = 640;
  img.height = 380;
  img.row_stride = 640;
  img.pixel_format = evp::image_t::PIXEL_GRAY8;
  img.compression = evp::image_t::COMPRESSION_RAW;
  img.size = 640 * 380;
  img.data.assign(static_cast<std::size_t>(img.size), 7);
  StopToken stop;
  std::thread spin([&] { rx.SpinUntil(stop, 20); });
  const int n = 20;
  for (int i = 0; i < n; ++i) {
    img.header.seq = i;
    img.header.utime = 1000 + i;
    ASSERT_TRUE(tx.Publish(channels::kImage, img));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // pacing a 50 Hz sender
  }
  for (int i = 0; i < 100 && rx.counters().Get("rx.IMAGE.ok") < n; ++i) {
    stop.WaitFor(std::chrono::milliseconds(20));
  }
  stop.RequestStop();
  spin.join();
  EXPECT_EQ(received, n);
  EXPECT_EQ(bytes, 640u * 380u);
}

}  // namespace
}  // namespace evp::transport
