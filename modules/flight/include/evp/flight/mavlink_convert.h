#pragma once
/// Frames between EVP (world ENU, body FLU, camera pose world_from_camera) and a PX4/ArduPilot
/// autopilot (local NED, body FRD), and the autopilot state gathered from its messages.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>

#include "evp/flight/flight_sim.h"
#include "evp/flight/mavlink.h"

namespace evp::flight {

/// The body pose for an autopilot.
struct NedPose {
  Eigen::Vector3d position_ned_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond ned_from_frd = Eigen::Quaterniond::Identity();
  double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;  ///< ZYX Euler angles of ned_from_frd
};

/// ENU/FLU rotation -> NED/FRD rotation, and back (the same map both ways).
Eigen::Quaterniond EnuFluToNedFrd(const Eigen::Quaterniond& enu_from_flu);
/// ZYX Euler (roll, pitch, yaw) of a rotation.
Eigen::Vector3d EulerZyx(const Eigen::Quaterniond& q);
/// Rotation from ZYX Euler angles.
Eigen::Quaterniond FromEulerZyx(double roll, double pitch, double yaw);

/// The body pose (camera pose composed with the mount of docs/architecture.md) in NED/FRD.
NedPose BodyPoseNed(const VisionPose& pose, const Eigen::Vector3d& camera_in_body_m);

/// VISION_POSITION_ESTIMATE of a pose: covariance from the pose's sigmas (first element NaN
/// when unknown), reset counter modulo 256.
mavlink::VisionPositionEstimate MakeVisionPositionEstimate(const VisionPose& pose,
                                                           const Eigen::Vector3d& camera_in_body_m,
                                                           double orientation_sigma_rad);
/// ODOMETRY of a pose: frame LOCAL_NED, child BODY_FRD, velocities unknown (NaN).
mavlink::Odometry MakeOdometry(const VisionPose& pose, const Eigen::Vector3d& camera_in_body_m,
                               double orientation_sigma_rad);

/// What the autopilot last told us.
struct AutopilotState {
  std::optional<mavlink::Heartbeat> heartbeat;
  std::optional<mavlink::SysStatus> sys_status;
  std::optional<mavlink::GpsRawInt> gps;
  std::optional<mavlink::Attitude> attitude;
  std::optional<mavlink::LocalPositionNed> local_position;
  std::optional<mavlink::DistanceSensor> distance;  ///< downward-facing only
  std::optional<Eigen::Vector3d> gps_origin;        ///< lat deg, lon deg, alt m of the first 3-D fix
  int64_t frames = 0;
  /// Takes one frame from the autopilot (other messages are ignored).
  void Apply(const mavlink::Frame& frame);
};

}  // namespace evp::flight
