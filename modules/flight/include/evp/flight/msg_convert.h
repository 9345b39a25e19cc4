#pragma once
/// Conversions between the flight library's types and the LCM messages (mission_cmd_t,
/// pose_t, telemetry_t, body_state_t).

#include <cstdint>
#include <deque>

#include "evp/body_state_t.hpp"
#include "evp/cmd_ack_t.hpp"
#include "evp/flight/flight_sim.h"
#include "evp/mission_cmd_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::flight {

/// mission_config_t.PATTERN_* as the MissionSpec pattern name; unknown codes become
/// "pattern <n>", which ValidateMission refuses.
std::string PatternName(int8_t pattern);
/// The inverse; -1 for an unknown name.
int8_t PatternCode(const std::string& name);

MissionSpec FromMessage(const evp::mission_config_t& msg);
evp::mission_config_t ToMessage(const MissionSpec& spec);
MissionCommand FromMessage(const evp::mission_cmd_t& msg);
VisionPose FromMessage(const evp::pose_t& msg);

/// Link statistics the node adds to telemetry.
struct LinkStats {
  int64_t images_sent = 0;
  int64_t poses_received = 0;
  int64_t poses_rejected = 0;
};

/// TELEMETRY from the simulator's sensors and state. `acks`: newest last.
evp::telemetry_t MakeTelemetry(const FlightSim& sim, int64_t seq, const LinkStats& link,
                               const std::deque<evp::cmd_ack_t>& acks);
/// GROUND_TRUTH from the true state.
evp::body_state_t MakeGroundTruth(const FlightSim& sim, int64_t seq);

}  // namespace evp::flight
