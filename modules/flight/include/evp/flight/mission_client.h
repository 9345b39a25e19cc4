#pragma once
/// The base-station side of MISSION_CMD: build a command, publish it, retransmit it with the
/// same command_id until a node acknowledges it (in TELEMETRY for evp-flight, in STATUS for any
/// node) or a timeout passes. Used by evp-mission and by tests.

#include <cstdint>
#include <optional>
#include <string>

#include "evp/common/stop_token.h"
#include "evp/flight/flight_sim.h"
#include "evp/mission_cmd_t.hpp"
#include "evp/transport/bus.h"

namespace evp::flight {

/// "configure", "start", "stop", "resume", "enable-estimation", "disable-estimation",
/// "reset-slam", "return", "land" -> mission_cmd_t.TYPE_*; nullopt for anything else.
std::optional<int> CommandTypeFromName(const std::string& name);

/// A command message. `mission`/`link` only for CONFIGURE (nullptr: not set).
evp::mission_cmd_t MakeCommand(int64_t command_id, int type, const MissionSpec* mission,
                               const LinkSpec* link, int64_t utime);

struct AckResult {
  enum Status { kAccepted, kRefused, kTimeout } status = kTimeout;
  std::string reason;  ///< refusal reason
  std::string node;    ///< who answered ("evp-flight" for TELEMETRY acks)
  int sends = 0;       ///< transmissions, retransmissions included
};

/// Publishes `cmd` on MISSION_CMD and waits for its acknowledgement from `from_node`
/// ("evp-flight", "evp-slam", ... or "any"), retransmitting every `retry_s`, for at most
/// `timeout_s` or until `stop`. Subscribes on `bus` on its first call. One thread.
class MissionClient {
 public:
  explicit MissionClient(transport::Bus* bus);
  AckResult SendAndWait(const evp::mission_cmd_t& cmd, const std::string& from_node,
                        double timeout_s, double retry_s, const StopToken& stop);

 private:
  void Offer(const std::string& node, int64_t id, bool accepted, const std::string& reason);
  transport::Bus* bus_;
  int64_t waiting_id_ = 0;
  std::string from_node_;
  std::optional<AckResult> result_;
};

}  // namespace evp::flight
