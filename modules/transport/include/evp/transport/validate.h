#pragma once
/// Validation of received messages: nullopt if acceptable, else a short reason used as a
/// counter name ("nan", "bad_size", "bad_dimensions", ...). One overload per message type; a
/// type without one is accepted as decoded.

#include <optional>
#include <string>

#include "evp/body_state_t.hpp"
#include "evp/image_t.hpp"
#include "evp/mission_cmd_t.hpp"
#include "evp/node_status_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/slam_map_t.hpp"
#include "evp/slam_status_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::transport {

using Reason = std::optional<std::string>;

Reason Validate(const evp::header_t& header);
Reason Validate(const evp::image_t& msg);
Reason Validate(const evp::pose_t& msg);
Reason Validate(const evp::telemetry_t& msg);
Reason Validate(const evp::mission_cmd_t& msg);
Reason Validate(const evp::body_state_t& msg);
Reason Validate(const evp::slam_map_t& msg);
Reason Validate(const evp::slam_status_t& msg);
Reason Validate(const evp::node_status_t& msg);

/// Fallback for types with no rules (procman messages, ...).
template <class T>
Reason Validate(const T&) {
  return std::nullopt;
}

}  // namespace evp::transport
