#include "evp/flight/mission_client.h"

#include "evp/common/time.h"
#include "evp/flight/msg_convert.h"
#include "evp/node_status_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::flight {

std::optional<int> CommandTypeFromName(const std::string& name) {
  if (name == "configure") return evp::mission_cmd_t::TYPE_CONFIGURE;
  if (name == "start") return evp::mission_cmd_t::TYPE_START;
  if (name == "stop") return evp::mission_cmd_t::TYPE_STOP;
  if (name == "resume") return evp::mission_cmd_t::TYPE_RESUME;
  if (name == "enable-estimation") return evp::mission_cmd_t::TYPE_ENABLE_ESTIMATION;
  if (name == "disable-estimation") return evp::mission_cmd_t::TYPE_DISABLE_ESTIMATION;
  if (name == "reset-slam") return evp::mission_cmd_t::TYPE_RESET_SLAM;
  if (name == "return") return evp::mission_cmd_t::TYPE_RETURN;
  if (name == "land") return evp::mission_cmd_t::TYPE_LAND;
  if (name == "save-map") return evp::mission_cmd_t::TYPE_SAVE_MAP;
  if (name == "load-map") return evp::mission_cmd_t::TYPE_LOAD_MAP;
  return std::nullopt;
}

evp::mission_cmd_t MakeCommand(int64_t command_id, int type, const MissionSpec* mission,
                               const LinkSpec* link, int64_t utime) {
  evp::mission_cmd_t c{};
  c.header.seq = 0;
  c.header.utime = utime;
  c.header.frame_id = "";
  c.command_id = command_id;
  c.type = static_cast<int8_t>(type);
  c.has_mission = mission != nullptr;
  if (mission) c.mission = ToMessage(*mission);
  c.mission.num_waypoints = static_cast<int32_t>(c.mission.waypoints.size());
  c.has_link = link != nullptr;
  if (link) {
    c.link.max_image_rate_hz = link->max_image_rate_hz;
    c.link.pose_timeout_s = link->pose_timeout_s;
    c.link.telemetry_rate_hz = link->telemetry_rate_hz;
  }
  return c;
}

MissionClient::MissionClient(transport::Bus* bus) : bus_(bus) {
  bus_->Subscribe<evp::telemetry_t>(channels::kTelemetry,
                                    [this](const evp::telemetry_t& t, const transport::RxInfo&) {
                                      for (const evp::cmd_ack_t& a : t.acks) {
                                        Offer("evp-flight", a.command_id, a.accepted, a.reason);
                                      }
                                    });
  bus_->Subscribe<evp::node_status_t>(channels::kStatus,
                                      [this](const evp::node_status_t& s, const transport::RxInfo&) {
                                        for (const evp::cmd_ack_t& a : s.acks) {
                                          Offer(s.node, a.command_id, a.accepted, a.reason);
                                        }
                                      });
}

void MissionClient::Offer(const std::string& node, int64_t id, bool accepted,
                          const std::string& reason) {
  if (result_ || id != waiting_id_) return;
  if (from_node_ != "any" && node != from_node_) return;
  AckResult r;
  r.status = accepted ? AckResult::kAccepted : AckResult::kRefused;
  r.reason = reason;
  r.node = node;
  result_ = r;
}

AckResult MissionClient::SendAndWait(const evp::mission_cmd_t& cmd, const std::string& from_node,
                                     double timeout_s, double retry_s, const StopToken& stop) {
  waiting_id_ = cmd.command_id;
  from_node_ = from_node;
  result_.reset();
  const int64_t start = MonotonicUs();
  const int64_t deadline = start + static_cast<int64_t>(timeout_s * 1e6);
  int64_t next_send = start;
  int sends = 0;
  evp::mission_cmd_t msg = cmd;
  while (!result_ && !stop.StopRequested()) {
    const int64_t now = MonotonicUs();
    if (now >= deadline) break;
    if (now >= next_send) {
      msg.header.seq = sends;
      msg.header.utime = WallTimeUs();
      bus_->Publish(channels::kMissionCmd, msg);
      ++sends;
      next_send = now + static_cast<int64_t>(retry_s * 1e6);
    }
    const int64_t wait_us = std::min(next_send, deadline) - MonotonicUs();
    bus_->HandleFor(static_cast<int>(std::clamp<int64_t>(wait_us / 1000, 1, 50)));
  }
  AckResult r = result_.value_or(AckResult{});
  r.sends = sends;
  return r;
}

}  // namespace evp::flight
