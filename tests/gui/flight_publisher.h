#pragma once
/// Publishes a CircleFlight on a Bus in (accelerated) real time, with scripted link trouble:
/// a POSE outage, a tracking loss with relocalization, IMAGE rejects reported in STATUS. Acts as
/// the drone for MISSION_CMD: acknowledges every command in TELEMETRY (RESET_SLAM refused).

#include <vector>

#include "circle_flight.h"
#include "evp/common/stop_token.h"
#include "evp/mission_cmd_t.hpp"
#include "evp/transport/bus.h"

namespace evp::gui::test {

struct FlightScript {
  double wall_s = 8.0;         ///< how long to publish, wall seconds
  double speed = 5.0;          ///< flight seconds per wall second
  double tick_s = 0.02;        ///< wall period of the truth/pose/telemetry messages
  double pose_gap_at_s = 2.0;  ///< wall time POSE (and IMAGE) stop; <0 = never
  double pose_gap_s = 0.9;     ///< how long they stay silent
  double lost_at_s = 4.0;      ///< wall time tracking is lost, then relocalized; <0 = never
  double rejects_at_s = 3.0;   ///< wall time the SLAM node starts reporting IMAGE rejects
};

/// Runs `script` on `bus` until done or `stop`. Returns the number of POSE messages sent;
/// `commands` (if not null) gets every MISSION_CMD received, in order.
int PublishCircleFlight(transport::Bus& bus, const FlightScript& script, const StopToken& stop,
                        std::vector<evp::mission_cmd_t>* commands = nullptr);

}  // namespace evp::gui::test
