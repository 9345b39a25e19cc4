#pragma once
/// Every LCM channel name of the project, in one place.
///
/// Several vehicles share one network by suffixing the channel with "/<vehicle_id>":
/// vehicle "d2" uses "IMAGE/d2". The default vehicle (empty id) uses the bare names.

#include <string>

namespace evp::channels {

inline constexpr const char* kImage = "IMAGE";              ///< evp::image_t, camera -> SLAM
inline constexpr const char* kPose = "POSE";                ///< evp::pose_t, SLAM -> drone
inline constexpr const char* kMissionCmd = "MISSION_CMD";   ///< evp::mission_cmd_t, base -> all
inline constexpr const char* kTelemetry = "TELEMETRY";      ///< evp::telemetry_t, drone -> base
inline constexpr const char* kGroundTruth = "GROUND_TRUTH"; ///< evp::body_state_t, simulator only
inline constexpr const char* kSlamMap = "SLAM_MAP";         ///< evp::slam_map_t, SLAM -> viewer
inline constexpr const char* kSlamStatus = "SLAM_STATUS";   ///< evp::slam_status_t, SLAM -> viewer
inline constexpr const char* kStatus = "STATUS";            ///< evp::node_status_t, every node

/// The channel `base` for vehicle `vehicle_id` ("" = default vehicle: `base` itself).
inline std::string ForVehicle(const std::string& base, const std::string& vehicle_id) {
  return vehicle_id.empty() ? base : base + "/" + vehicle_id;
}

}  // namespace evp::channels
