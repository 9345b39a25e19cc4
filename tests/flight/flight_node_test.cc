// The flight node over memq://: telemetry rate, acknowledgements of good and bad commands,
// ground truth, pose rejection counts, clean stop.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "evp/common/options.h"
#include "evp/common/time.h"
#include "evp/flight/flight_node.h"
#include "evp/flight/mission_client.h"
#include "evp/flight/msg_convert.h"

namespace evp::flight {
namespace {

/// What the test hears on the bus (callbacks run on the node's spin thread).
struct Heard {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<evp::telemetry_t> telemetry;
  std::vector<int64_t> telemetry_recv_us;
  std::map<int64_t, evp::cmd_ack_t> acks;
  int64_t ground_truth = 0;
  evp::body_state_t last_truth{};
};

class FlightNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    transport::TransportOptions t;
    t.lcm_url = "memq://";
    bus_ = std::make_unique<transport::Bus>(t);
    bus_->Subscribe<evp::telemetry_t>(channels::kTelemetry,
                                      [this](const evp::telemetry_t& m, const transport::RxInfo&) {
                                        std::lock_guard<std::mutex> l(heard_.mutex);
                                        heard_.telemetry.push_back(m);
                                        heard_.telemetry_recv_us.push_back(MonotonicUs());
                                        for (const auto& a : m.acks) heard_.acks[a.command_id] = a;
                                        heard_.cv.notify_all();
                                      });
    bus_->Subscribe<evp::body_state_t>(channels::kGroundTruth,
                                       [this](const evp::body_state_t& m, const transport::RxInfo&) {
                                         std::lock_guard<std::mutex> l(heard_.mutex);
                                         ++heard_.ground_truth;
                                         heard_.last_truth = m;
                                       });
    options_.speed = 1.0;
    options_.count_images = false;
    options_.flight.seed = 51;
    node_ = std::make_unique<FlightNode>(options_, bus_.get(), WallTimeUs());
    runner_ = std::thread([this] { node_->Run(stop_); });
  }
  void TearDown() override {
    if (runner_.joinable()) {
      stop_.RequestStop();
      runner_.join();
    }
  }

  /// Publishes a command and waits (up to 2 s) for its acknowledgement in TELEMETRY.
  std::optional<evp::cmd_ack_t> Send(int64_t id, int type, const MissionSpec* mission = nullptr) {
    bus_->Publish(channels::kMissionCmd, MakeCommand(id, type, mission, nullptr, WallTimeUs()));
    std::unique_lock<std::mutex> l(heard_.mutex);
    heard_.cv.wait_for(l, std::chrono::seconds(2), [&] { return heard_.acks.count(id) > 0; });
    if (!heard_.acks.count(id)) return std::nullopt;
    return heard_.acks[id];
  }

  Heard heard_;
  FlightNodeOptions options_;
  std::unique_ptr<transport::Bus> bus_;
  std::unique_ptr<FlightNode> node_;
  StopToken stop_;
  std::thread runner_;
};

TEST_F(FlightNodeTest, TelemetryAtLeast50HzWithAcks) {
  std::optional<evp::cmd_ack_t> a = Send(11, kCmdStart);
  ASSERT_TRUE(a.has_value());
  EXPECT_FALSE(a->accepted);
  EXPECT_EQ(a->reason, "start while not configured");
  a = Send(12, 99);
  ASSERT_TRUE(a.has_value());
  EXPECT_FALSE(a->accepted);
  EXPECT_EQ(a->reason, "unknown command type 99");
  MissionSpec m;
  m.pattern = "circle";
  m.altitude_m = 2;
  m.circle_radius_m = 2.2;
  m.speed_m_s = 1;
  a = Send(13, kCmdConfigure, &m);
  ASSERT_TRUE(a.has_value());
  EXPECT_TRUE(a->accepted) << a->reason;
  m.waypoints.resize(1);
  m.pattern = "waypoints";
  m.waypoints[0].position_m = {std::nan(""), 0, 2};
  a = Send(14, kCmdConfigure, &m);
  ASSERT_TRUE(a.has_value());
  EXPECT_FALSE(a->accepted);
  EXPECT_NE(a->reason.find("not finite"), std::string::npos) << a->reason;
  // Let the GPS get a fix (the node started less than a second ago), then start.
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  a = Send(15, kCmdStart);
  ASSERT_TRUE(a.has_value());
  EXPECT_TRUE(a->accepted) << a->reason;

  // Invalid poses: the bus rejects NaN, the simulator rejects non-metric ones.
  evp::pose_t p{};
  p.header.utime = WallTimeUs();
  p.header.frame_id = "first_camera";
  p.frame_convention = evp::pose_t::FRAME_FIRST_CAMERA_UP_TO_SCALE;
  p.orientation_wxyz[0] = 1;
  p.tracking_state = evp::pose_t::STATE_OK;
  bus_->Publish(channels::kPose, p);
  p.header.seq = 1;
  p.position_m[0] = std::nan("");
  bus_->Publish(channels::kPose, p);

  std::this_thread::sleep_for(std::chrono::seconds(2));
  std::lock_guard<std::mutex> l(heard_.mutex);
  ASSERT_GT(heard_.telemetry.size(), 50u);
  const evp::telemetry_t& first = heard_.telemetry.front();
  const evp::telemetry_t& last = heard_.telemetry.back();
  const double sim_rate = (heard_.telemetry.size() - 1) / ((last.header.utime - first.header.utime) * 1e-6);
  const double wall_rate = (heard_.telemetry.size() - 1) /
                           ((heard_.telemetry_recv_us.back() - heard_.telemetry_recv_us.front()) * 1e-6);
  std::printf("telemetry: %zu messages, %.1f Hz (simulated time), %.1f Hz (wall clock)\n",
              heard_.telemetry.size(), sim_rate, wall_rate);
  EXPECT_GE(sim_rate, 50.0);
  EXPECT_GE(wall_rate, 48.0);
  for (std::size_t i = 1; i < heard_.telemetry.size(); ++i) {
    EXPECT_EQ(heard_.telemetry[i].header.seq, heard_.telemetry[i - 1].header.seq + 1);
  }
  EXPECT_EQ(last.mission_state, evp::telemetry_t::MISSION_TAKING_OFF);
  EXPECT_EQ(last.gps_fix, evp::telemetry_t::GPS_3D);
  EXPECT_NEAR(last.accel_m_s2[2], 9.81, 3.0);
  EXPECT_EQ(last.poses_received, 2);
  EXPECT_EQ(last.poses_rejected, 2);
  EXPECT_GT(last.pose_age_s, 0.5f);
  EXPECT_LE(last.num_acks, options_.max_acks_in_telemetry);
  EXPECT_EQ(last.acks.back().command_id, 15);  // newest last
  EXPECT_GT(heard_.ground_truth, 400);         // 200 Hz
  EXPECT_GT(heard_.last_truth.position_m[2], 0.1);  // climbing
  EXPECT_NEAR(heard_.last_truth.camera_orientation_wxyz[0] * heard_.last_truth.camera_orientation_wxyz[0] +
                  heard_.last_truth.camera_orientation_wxyz[1] * heard_.last_truth.camera_orientation_wxyz[1] +
                  heard_.last_truth.camera_orientation_wxyz[2] * heard_.last_truth.camera_orientation_wxyz[2] +
                  heard_.last_truth.camera_orientation_wxyz[3] * heard_.last_truth.camera_orientation_wxyz[3],
              1.0, 1e-9);
}

TEST_F(FlightNodeTest, StopsPromptly) {
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const int64_t t0 = MonotonicUs();
  stop_.RequestStop();
  runner_.join();
  const double took_s = (MonotonicUs() - t0) * 1e-6;
  std::printf("node stopped in %.3f s\n", took_s);
  EXPECT_LT(took_s, 0.5);
  EXPECT_GT(node_->telemetry_published(), 5);
}

TEST(FlightNodeOptions, ExampleConfigIsValidAndStrict) {
  const char* src = std::getenv("EVP_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  const FlightNodeOptions o = LoadOptionsFile<FlightNodeOptions>(std::string(src) + "/config/flight/sim.yaml");
  EXPECT_DOUBLE_EQ(o.flight.sensors.gps.denied_from_s, 60.0);
  FlightNodeOptions bad;
  EXPECT_THROW(ReadOptions(ParseYaml("flight: {step_hz: 100}\n", "t"), "", &bad), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("flight: {quad: {mass: 2}}\n", "t"), "", &bad), ConfigError);
}

TEST(MessageConversion, MissionRoundTripAndUnknownPattern) {
  MissionSpec m;
  m.pattern = "waypoints";
  m.waypoints.resize(2);
  m.waypoints[1].position_m = {1, 2, 3};
  m.waypoints[1].hold_s = 4;
  const evp::mission_cmd_t c = MakeCommand(5, kCmdConfigure, &m, nullptr, 1);
  EXPECT_EQ(c.mission.num_waypoints, 2);
  const MissionCommand back = FromMessage(c);
  EXPECT_TRUE(back.has_mission);
  EXPECT_FALSE(back.has_link);
  EXPECT_EQ(back.mission.pattern, "waypoints");
  EXPECT_DOUBLE_EQ(back.mission.waypoints[1].position_m[2], 3);
  EXPECT_DOUBLE_EQ(back.mission.waypoints[1].hold_s, 4);
  evp::mission_config_t bad = c.mission;
  bad.pattern = 7;
  const std::optional<std::string> why = ValidateMission(FromMessage(bad), MissionLimits{});
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("unknown mission pattern 'pattern 7'"), std::string::npos);
}

}  // namespace
}  // namespace evp::flight
