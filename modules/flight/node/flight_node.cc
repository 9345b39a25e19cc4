#include "evp/flight/flight_node.h"

#include <thread>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/time.h"
#include "evp/flight/msg_convert.h"
#include "evp/image_t.hpp"
#include "evp/node_status_t.hpp"

namespace evp::flight {

namespace {
// Startup commands use ids far below any an operator would send (evp-mission uses the time).
constexpr int64_t kStartupCommandId = 1;
// Behind schedule by more than this, the pacing gives up catching up, microseconds.
constexpr int64_t kMaxLagUs = 500000;
}  // namespace

void FlightNodeOptions::Check() const {
  EVP_CONFIG_CHECK(speed >= 0 && speed <= 100, "speed in [0, 100]");
  EVP_CONFIG_CHECK(telemetry_rate_hz >= 50 && telemetry_rate_hz <= 400, "telemetry_rate_hz in [50, 400]");
  EVP_CONFIG_CHECK(ground_truth_every_steps >= 1, "ground_truth_every_steps must be >= 1");
  EVP_CONFIG_CHECK(max_acks_in_telemetry >= 1 && max_acks_in_telemetry <= 64,
                   "max_acks_in_telemetry in [1, 64]");
  EVP_CONFIG_CHECK(startup_delay_s >= 0, "startup_delay_s must be >= 0");
  EVP_CONFIG_CHECK(duration_s >= 0, "duration_s must be >= 0");
  EVP_CONFIG_CHECK(!start || !mission_file.empty(), "start needs a mission_file");
  transport.Check();
  flight.Check();
}

FlightNode::FlightNode(const FlightNodeOptions& options, transport::Bus* bus, int64_t start_utime)
    : options_(options), bus_(bus), sim_(options.flight, start_utime), status_(bus, "evp-flight") {
  if (!options_.mission_file.empty()) {
    startup_mission_ = LoadOptionsFile<MissionSpec>(options_.mission_file);
  }
  bus_->Subscribe<evp::mission_cmd_t>(
      channels::kMissionCmd,
      [this](const evp::mission_cmd_t& m, const transport::RxInfo&) { commands_.Push(m); });
  bus_->Subscribe<evp::pose_t>(
      channels::kPose, [this](const evp::pose_t& p, const transport::RxInfo&) { poses_.Push(p); },
      100);
  if (options_.count_images) {
    bus_->Subscribe<evp::image_t>(
        channels::kImage, [this](const evp::image_t&, const transport::RxInfo&) { ++images_seen_; },
        5);
  }
}

void FlightNode::Acknowledge(const CommandAck& ack) {
  evp::cmd_ack_t a;
  a.command_id = ack.id;
  a.accepted = ack.accepted;
  a.reason = ack.reason;
  acks_.push_back(a);
  while (static_cast<int>(acks_.size()) > options_.max_acks_in_telemetry) acks_.pop_front();
  status_.Ack(ack.id, ack.accepted, ack.reason);
  status_.counters().Add(ack.accepted ? "commands.accepted" : "commands.refused");
  // Logged with the simulator's events (TakeEvents).
}

void FlightNode::DrainInputs() {
  while (std::optional<evp::mission_cmd_t> m = commands_.TryPop()) {
    status_.counters().Add("commands.received");
    if (std::optional<CommandAck> ack = sim_.HandleCommand(FromMessage(*m))) {
      Acknowledge(*ack);
      // The ack goes out at once (not only with the next periodic TELEMETRY).
      PublishTelemetry();
    }
  }
  while (std::optional<evp::pose_t> p = poses_.TryPop()) {
    const PoseVerdict v = sim_.AddPose(FromMessage(*p));
    status_.counters().Add(std::string("poses.") + ToString(v));
  }
}

void FlightNode::StartupCommands() {
  startup_done_ = true;
  int64_t id = kStartupCommandId;
  if (startup_mission_) {
    MissionCommand c;
    c.id = id++;
    c.type = kCmdConfigure;
    c.has_mission = true;
    c.mission = *startup_mission_;
    Acknowledge(*sim_.HandleCommand(c));
  }
  if (options_.enable_estimation) {
    MissionCommand c;
    c.id = id++;
    c.type = kCmdEnableEstimation;
    Acknowledge(*sim_.HandleCommand(c));
  }
  if (options_.start) {
    MissionCommand c;
    c.id = id++;
    c.type = kCmdStart;
    Acknowledge(*sim_.HandleCommand(c));
  }
}

void FlightNode::PublishTelemetry() {
  LinkStats link;
  link.images_sent = images_seen_.load();
  const int64_t bus_rejects = bus_->counters().SumPrefix("rx." + bus_->Channel(channels::kPose) + ".rejected");
  link.poses_received = sim_.poses_received() + bus_rejects;
  link.poses_rejected = sim_.poses_rejected() + bus_rejects;
  bus_->Publish(channels::kTelemetry, MakeTelemetry(sim_, telemetry_seq_++, link, acks_));
}

void FlightNode::PublishGroundTruth() {
  bus_->Publish(channels::kGroundTruth, MakeGroundTruth(sim_, ground_truth_seq_++));
}

void FlightNode::Run(const StopToken& stop) {
  StopToken spin_stop;
  std::thread spinner([&] { bus_->SpinUntil(spin_stop, 50); });
  int64_t wall_origin_us = MonotonicUs();
  double sim_origin_s = sim_.elapsed_s();
  int64_t step = 0;
  next_telemetry_s_ = sim_.elapsed_s();
  while (!stop.StopRequested()) {
    if (options_.duration_s > 0 && sim_.elapsed_s() >= options_.duration_s) break;
    if (options_.speed > 0) {
      const int64_t due_us =
          wall_origin_us + static_cast<int64_t>((sim_.elapsed_s() - sim_origin_s) / options_.speed * 1e6);
      const int64_t now_us = MonotonicUs();
      if (due_us > now_us) {
        if (stop.WaitFor(std::chrono::microseconds(due_us - now_us))) break;
      } else if (now_us - due_us > kMaxLagUs) {
        status_.counters().Add("pacing.lag_resets");  // too slow for this speed: restart the schedule
        wall_origin_us = now_us;
        sim_origin_s = sim_.elapsed_s();
      }
    }
    DrainInputs();
    if (!startup_done_ && sim_.elapsed_s() >= options_.startup_delay_s) StartupCommands();
    sim_.Step();
    ++step;
    for (const std::string& e : sim_.TakeEvents()) {
      const bool bad = e.find("FAILSAFE") != std::string::npos || e.find("refused") != std::string::npos;
      status_.Event(bad ? evp::node_status_t::LEVEL_WARN : evp::node_status_t::LEVEL_OK, e);
    }
    if (step % options_.ground_truth_every_steps == 0) PublishGroundTruth();
    const double rate = sim_.link().telemetry_rate_hz > 0 ? sim_.link().telemetry_rate_hz
                                                          : options_.telemetry_rate_hz;
    if (sim_.elapsed_s() + 1e-9 >= next_telemetry_s_) {
      PublishTelemetry();
      next_telemetry_s_ += 1.0 / rate;
      if (next_telemetry_s_ < sim_.elapsed_s()) next_telemetry_s_ = sim_.elapsed_s() + 1.0 / rate;
    }
    status_.MaybePublish();
  }
  spin_stop.RequestStop();
  spinner.join();
}

}  // namespace evp::flight
