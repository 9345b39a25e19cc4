#include "evp/transport/validate.h"

#include <cmath>

namespace evp::transport {
namespace {

template <class It>
bool AllFinite(It begin, It end) {
  for (It it = begin; it != end; ++it) {
    if (!std::isfinite(*it)) return false;
  }
  return true;
}

template <class T, std::size_t N>
bool AllFinite(const T (&a)[N]) {
  return AllFinite(a, a + N);
}

bool UnitQuaternion(const double (&q)[4], double tol = 1e-3) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return std::isfinite(n) && std::abs(n - 1.0) < tol;
}

}  // namespace

Reason Validate(const evp::header_t& header) {
  if (header.seq < 0) return "bad_seq";
  if (header.utime < 0) return "bad_time";
  return std::nullopt;
}

Reason Validate(const evp::image_t& msg) {
  if (auto r = Validate(msg.header)) return r;
  if (msg.size != static_cast<int32_t>(msg.data.size())) return "bad_size";
  if (msg.width <= 0 || msg.height <= 0 || msg.width > 16384 || msg.height > 16384) {
    return "bad_dimensions";
  }
  int channels = 0;
  switch (msg.pixel_format) {
    case evp::image_t::PIXEL_GRAY8: channels = 1; break;
    case evp::image_t::PIXEL_BGR8:
    case evp::image_t::PIXEL_RGB8: channels = 3; break;
    default: return "bad_pixel_format";
  }
  switch (msg.compression) {
    case evp::image_t::COMPRESSION_RAW:
      if (msg.row_stride < msg.width * channels) return "bad_stride";
      if (static_cast<int64_t>(msg.row_stride) * msg.height != msg.size) return "bad_size";
      break;
    case evp::image_t::COMPRESSION_JPEG:
      if (msg.size < 4) return "bad_size";
      break;
    default: return "bad_compression";
  }
  return std::nullopt;
}

Reason Validate(const evp::pose_t& msg) {
  if (auto r = Validate(msg.header)) return r;
  if (msg.tracking_state < evp::pose_t::STATE_INITIALIZING ||
      msg.tracking_state > evp::pose_t::STATE_DISABLED) {
    return "bad_state";
  }
  const bool valid = msg.tracking_state == evp::pose_t::STATE_OK ||
                     msg.tracking_state == evp::pose_t::STATE_RELOCALIZED;
  if (valid) {
    if (!AllFinite(msg.position_m) || !AllFinite(msg.orientation_wxyz)) return "nan";
    if (!UnitQuaternion(msg.orientation_wxyz)) return "bad_quaternion";
  }
  if (msg.tracked_features < 0 || msg.reset_counter < 0) return "bad_count";
  return std::nullopt;
}

Reason Validate(const evp::telemetry_t& msg) {
  if (auto r = Validate(msg.header)) return r;
  if (msg.num_acks != static_cast<int32_t>(msg.acks.size())) return "bad_size";
  // Sensor fields may legitimately be missing (NaN marks "no reading"), but the attitude is
  // always present.
  if (!AllFinite(msg.attitude_wxyz)) return "nan";
  if (!UnitQuaternion(msg.attitude_wxyz)) return "bad_quaternion";
  return std::nullopt;
}

Reason Validate(const evp::mission_cmd_t& msg) {
  // Only structure here: semantic problems (NaN waypoints, out-of-range values) are refused by
  // the receiver with a reason in its acknowledgement.
  if (auto r = Validate(msg.header)) return r;
  if (msg.mission.num_waypoints != static_cast<int32_t>(msg.mission.waypoints.size())) {
    return "bad_size";
  }
  return std::nullopt;
}

Reason Validate(const evp::body_state_t& msg) {
  if (auto r = Validate(msg.header)) return r;
  if (!AllFinite(msg.position_m) || !AllFinite(msg.orientation_wxyz) ||
      !AllFinite(msg.camera_position_m) || !AllFinite(msg.camera_orientation_wxyz)) {
    return "nan";
  }
  return std::nullopt;
}

Reason Validate(const evp::slam_map_t& msg) {
  if (auto r = Validate(msg.header)) return r;
  if (msg.num_keyframes != static_cast<int32_t>(msg.keyframes.size()) ||
      msg.num_points != static_cast<int32_t>(msg.points_m.size())) {
    return "bad_size";
  }
  return std::nullopt;
}

Reason Validate(const evp::slam_status_t& msg) { return Validate(msg.header); }

Reason Validate(const evp::node_status_t& msg) {
  if (auto r = Validate(msg.header)) return r;
  if (msg.num_counters != static_cast<int32_t>(msg.counters.size()) ||
      msg.num_acks != static_cast<int32_t>(msg.acks.size())) {
    return "bad_size";
  }
  return std::nullopt;
}

}  // namespace evp::transport
