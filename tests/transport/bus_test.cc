#include "evp/transport/bus.h"

#include <gtest/gtest.h>

#include "evp/transport/status_reporter.h"

namespace evp::transport {
namespace {

TransportOptions Memq(const std::string& vehicle = "") {
  TransportOptions o;
  o.lcm_url = "memq://";
  o.vehicle_id = vehicle;
  return o;
}

evp::pose_t GoodPose(int64_t seq, int64_t utime) {
  evp::pose_t p{};
  p.header.seq = seq;
  p.header.utime = utime;
  p.header.frame_id = "world";
  p.orientation_wxyz[0] = 1.0;
  p.tracking_state = evp::pose_t::STATE_OK;
  return p;
}

// Handles whatever is queued (memq delivers on handle()).
void Drain(Bus& bus) {
  while (bus.HandleFor(0) > 0) {
  }
}

TEST(Bus, RoundTripOnMemq) {
  Bus bus(Memq());
  std::vector<evp::pose_t> got;
  bus.Subscribe<evp::pose_t>(channels::kPose,
                             [&](const evp::pose_t& p, const RxInfo& rx) {
                               EXPECT_EQ(rx.channel, "POSE");
                               got.push_back(p);
                             });
  evp::pose_t p = GoodPose(3, 1000);
  p.position_m[0] = 1.5;
  ASSERT_TRUE(bus.Publish(channels::kPose, p));
  Drain(bus);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].header.seq, 3);
  EXPECT_DOUBLE_EQ(got[0].position_m[0], 1.5);
  EXPECT_EQ(bus.counters().Get("rx.POSE.ok"), 1);
}

TEST(Bus, TruncatedAndPaddedMessagesAreRejectedAndCounted) {
  Bus bus(Memq());
  int calls = 0;
  bus.Subscribe<evp::pose_t>(channels::kPose, [&](const evp::pose_t&, const RxInfo&) { ++calls; });
  const evp::pose_t p = GoodPose(0, 10);
  std::vector<uint8_t> buf(p.getEncodedSize());
  p.encode(buf.data(), 0, static_cast<int>(buf.size()));
  bus.lcm().publish("POSE", buf.data(), static_cast<unsigned>(buf.size() / 2));  // truncated
  std::vector<uint8_t> padded = buf;
  padded.push_back(0);
  bus.lcm().publish("POSE", padded.data(), static_cast<unsigned>(padded.size()));  // trailing
  std::vector<uint8_t> garbage(buf.size(), 0xAB);
  bus.lcm().publish("POSE", garbage.data(), static_cast<unsigned>(garbage.size()));  // bad hash
  Drain(bus);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(bus.counters().Get("rx.POSE.rejected.undecodable"), 2);
  EXPECT_EQ(bus.counters().Get("rx.POSE.rejected.bad_size"), 1);
}

TEST(Bus, NegativeArrayLengthDoesNotCrash) {
  Bus bus(Memq());
  int calls = 0;
  bus.Subscribe<evp::image_t>(channels::kImage, [&](const evp::image_t&, const RxInfo&) { ++calls; });
  evp::image_t img{};
  img.width = img.height = 2;
  img.pixel_format = evp::image_t::PIXEL_GRAY8;
  img.row_stride = 2;
  img.size = 4;
  img.data.assign(4, 0);
  std::vector<uint8_t> buf(img.getEncodedSize());
  img.encode(buf.data(), 0, static_cast<int>(buf.size()));
  // The size field sits right before the 4 data bytes: make it -1.
  const std::size_t size_at = buf.size() - 4 - 4;
  buf[size_at] = buf[size_at + 1] = buf[size_at + 2] = buf[size_at + 3] = 0xFF;
  bus.lcm().publish("IMAGE", buf.data(), static_cast<unsigned>(buf.size()));
  Drain(bus);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(bus.counters().SumPrefix("rx.IMAGE.rejected."), 1);
}

TEST(Bus, NanAndTimeGoingBackwardsAreRejected) {
  TransportOptions o = Memq();
  o.max_time_backwards_us = 100;
  Bus bus(o);
  std::vector<int64_t> seqs;
  bus.Subscribe<evp::pose_t>(channels::kPose,
                             [&](const evp::pose_t& p, const RxInfo&) { seqs.push_back(p.header.seq); });
  bus.Publish(channels::kPose, GoodPose(0, 10000));
  evp::pose_t nan = GoodPose(1, 10001);
  nan.position_m[1] = std::nan("");
  bus.Publish(channels::kPose, nan);
  bus.Publish(channels::kPose, GoodPose(2, 9950));   // 50 us back: within the bound
  bus.Publish(channels::kPose, GoodPose(3, 5000));   // far back: rejected
  bus.Publish(channels::kPose, GoodPose(4, 20000));
  Drain(bus);
  EXPECT_EQ(seqs, (std::vector<int64_t>{0, 2, 4}));
  EXPECT_EQ(bus.counters().Get("rx.POSE.rejected.nan"), 1);
  EXPECT_EQ(bus.counters().Get("rx.POSE.rejected.time_backwards"), 1);
}

TEST(Bus, HandlerExceptionIsContained) {
  Bus bus(Memq());
  int calls = 0;
  bus.Subscribe<evp::pose_t>(channels::kPose, [&](const evp::pose_t&, const RxInfo&) {
    ++calls;
    throw std::runtime_error("boom");
  });
  bus.Publish(channels::kPose, GoodPose(0, 1));
  bus.Publish(channels::kPose, GoodPose(1, 2));
  Drain(bus);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(bus.counters().Get("rx.POSE.handler_error"), 2);
}

TEST(Bus, VehiclesAreKeptApart) {
  Bus d1(Memq());
  // Two buses on memq:// are separate worlds, so emulate two vehicles on one bus instead.
  Bus& bus = d1;
  int default_calls = 0, d2_calls = 0;
  bus.Subscribe<evp::pose_t>(channels::kPose, [&](const evp::pose_t&, const RxInfo&) { ++default_calls; });
  bus.SubscribeOnChannel<evp::pose_t>(channels::ForVehicle(channels::kPose, "d2"),
                                      [&](const evp::pose_t&, const RxInfo&) { ++d2_calls; });
  bus.PublishOnChannel("POSE/d2", GoodPose(0, 1));
  bus.PublishOnChannel("POSE/d2", GoodPose(1, 2));
  bus.Publish(channels::kPose, GoodPose(0, 1));
  Drain(bus);
  EXPECT_EQ(default_calls, 1);
  EXPECT_EQ(d2_calls, 2);
  Bus d2(Memq("d2"));
  EXPECT_EQ(d2.Channel(channels::kImage), "IMAGE/d2");
  EXPECT_EQ(d1.Channel(channels::kImage), "IMAGE");
}

TEST(Bus, UrlGetsReceiveBufferAndEnvDefault) {
  TransportOptions o;
  o.lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  EXPECT_EQ(MakeLcmUrl(o), "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304");
  o.lcm_url = "udpm://239.255.76.67:7667";
  EXPECT_EQ(MakeLcmUrl(o), "udpm://239.255.76.67:7667?recv_buf_size=4194304");
  o.lcm_url = "udpm://239.255.76.67:7667?recv_buf_size=100000";
  EXPECT_EQ(MakeLcmUrl(o), o.lcm_url);
  o.lcm_url = "";
  setenv("LCM_DEFAULT_URL", "memq://", 1);
  EXPECT_EQ(MakeLcmUrl(o), "memq://");
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(MakeLcmUrl(o), "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304");
}

TEST(Bus, BadOptionsAndBadUrlFailClearly) {
  TransportOptions o = Memq();
  o.vehicle_id = "a b";
  EXPECT_THROW({ Bus bus(o); }, ConfigError);
  o = Memq();
  o.lcm_url = "nosuchprovider://x";
  EXPECT_THROW({ Bus bus(o); }, TransportError);
}

TEST(StatusReporter, CarriesCountersAndAcks) {
  Bus bus(Memq());
  StatusReporter status(&bus, "evp-test");
  std::vector<evp::node_status_t> got;
  bus.Subscribe<evp::node_status_t>(channels::kStatus,
                                    [&](const evp::node_status_t& s, const RxInfo&) { got.push_back(s); });
  status.counters().Add("images_dropped", 3);
  status.Ack(42, false, "start while not configured");
  status.Publish();
  Drain(bus);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].node, "evp-test");
  ASSERT_EQ(got[0].num_acks, 1);
  EXPECT_EQ(got[0].acks[0].command_id, 42);
  EXPECT_FALSE(got[0].acks[0].accepted);
  bool found = false;
  for (const auto& c : got[0].counters) found |= (c.name == "images_dropped" && c.value == 3);
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace evp::transport
