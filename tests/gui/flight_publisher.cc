#include "flight_publisher.h"

#include <mutex>
#include <vector>

#include "evp/common/channels.h"
#include "evp/common/time.h"
#include "evp/mission_cmd_t.hpp"

namespace evp::gui::test {

int PublishCircleFlight(transport::Bus& bus, const FlightScript& script, const StopToken& stop,
                        std::vector<evp::mission_cmd_t>* commands) {
  CircleFlight flight;
  flight.t0_utime = WallTimeUs();
  std::mutex mutex;
  std::vector<evp::cmd_ack_t> acks;
  bus.Subscribe<evp::mission_cmd_t>(
      channels::kMissionCmd, [&](const evp::mission_cmd_t& cmd, const transport::RxInfo&) {
        evp::cmd_ack_t ack;
        ack.command_id = cmd.command_id;
        ack.accepted = cmd.type != evp::mission_cmd_t::TYPE_RESET_SLAM;
        ack.reason = ack.accepted ? "" : "SLAM reset refused while flying on vision";
        std::lock_guard<std::mutex> lock(mutex);
        acks.push_back(ack);
        if (commands) commands->push_back(cmd);
      });
  const int64_t start = MonotonicUs();
  int poses = 0;
  int64_t next_slow_us = 0;
  for (int64_t tick = 0;; ++tick) {
    const int64_t due = start + static_cast<int64_t>(tick * script.tick_s * 1e6);
    while (bus.HandleFor(0) > 0) {
    }
    const int64_t now = MonotonicUs();
    if (due > now && stop.WaitFor(std::chrono::microseconds(due - now))) break;
    const double wall = 1e-6 * static_cast<double>(due - start);
    if (wall > script.wall_s) break;
    const double t = wall * script.speed;
    const bool in_gap = script.pose_gap_at_s >= 0 && wall >= script.pose_gap_at_s &&
                        wall < script.pose_gap_at_s + script.pose_gap_s;
    bus.Publish(channels::kGroundTruth, flight.Truth(t));
    evp::telemetry_t tm = flight.Telemetry(t);
    {
      std::lock_guard<std::mutex> lock(mutex);
      tm.acks = acks;
      tm.num_acks = static_cast<int32_t>(acks.size());
    }
    bus.Publish(channels::kTelemetry, tm);
    if (!in_gap) {
      int8_t state = evp::pose_t::STATE_OK;
      if (script.lost_at_s >= 0 && wall >= script.lost_at_s && wall < script.lost_at_s + 0.3) {
        state = evp::pose_t::STATE_LOST;
      } else if (script.lost_at_s >= 0 && wall >= script.lost_at_s + 0.3 &&
                 flight.reset_counter == 0) {
        flight.reset_counter = 1;
        state = evp::pose_t::STATE_RELOCALIZED;
      }
      bus.Publish(channels::kImage, flight.Image(t));
      bus.Publish(channels::kPose, flight.Pose(t, state));
      bus.Publish(channels::kSlamStatus, flight.Status(t));
      ++poses;
    }
    if (due - start >= next_slow_us) {
      next_slow_us += 1000000;
      bus.Publish(channels::kSlamMap, flight.Map(t));
      // Two increases of an IMAGE reject counter: 0 -> 3 -> 5.
      int64_t rejects = 0;
      if (script.rejects_at_s >= 0 && wall >= script.rejects_at_s) {
        rejects = wall >= script.rejects_at_s + 1.0 ? 5 : 3;
      }
      bus.Publish(channels::kStatus, flight.NodeStatus(t, "evp-slam", rejects));
    }
  }
  return poses;
}

}  // namespace evp::gui::test
