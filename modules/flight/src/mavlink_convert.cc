#include "evp/flight/mavlink_convert.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace evp::flight {

namespace {
constexpr uint8_t kRotationPitch270 = 25;  // MAV_SENSOR_ROTATION_PITCH_270: facing down
constexpr double kDegE7 = 1e-7;

// ENU <-> NED axes (x<->y, z negated) and FLU <-> FRD (y, z negated).
Eigen::Matrix3d EnuToNed() {
  Eigen::Matrix3d t;
  t << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return t;
}
Eigen::Matrix3d FluToFrd() { return Eigen::Vector3d(1, -1, -1).asDiagonal(); }

void FillCovariance(float* cov, double position_sigma, double orientation_sigma) {
  for (int i = 0; i < 21; ++i) cov[i] = 0;
  if (!(position_sigma > 0) || !(orientation_sigma > 0)) {
    cov[0] = std::numeric_limits<float>::quiet_NaN();  // unknown
    return;
  }
  // Upper triangle, row-major: diagonal entries at 0, 6, 11, 15, 18, 20.
  const int diag[6] = {0, 6, 11, 15, 18, 20};
  for (int i = 0; i < 3; ++i) cov[diag[i]] = static_cast<float>(position_sigma * position_sigma);
  for (int i = 3; i < 6; ++i) cov[diag[i]] = static_cast<float>(orientation_sigma * orientation_sigma);
}
}  // namespace

Eigen::Quaterniond EnuFluToNedFrd(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = EnuToNed() * q.toRotationMatrix() * FluToFrd();
  return Eigen::Quaterniond(r).normalized();
}

Eigen::Vector3d EulerZyx(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.toRotationMatrix();
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw);
}

Eigen::Quaterniond FromEulerZyx(double roll, double pitch, double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

NedPose BodyPoseNed(const VisionPose& pose, const Eigen::Vector3d& camera_in_body) {
  const Eigen::Quaterniond world_from_body =
      (pose.world_from_camera.normalized() * BodyFromCameraRotation().conjugate()).normalized();
  const Eigen::Vector3d body_enu = pose.camera_position_m - world_from_body * camera_in_body;
  NedPose n;
  n.position_ned_m = EnuToNed() * body_enu;
  n.ned_from_frd = EnuFluToNedFrd(world_from_body);
  const Eigen::Vector3d e = EulerZyx(n.ned_from_frd);
  n.roll_rad = e.x();
  n.pitch_rad = e.y();
  n.yaw_rad = e.z();
  return n;
}

mavlink::VisionPositionEstimate MakeVisionPositionEstimate(const VisionPose& pose,
                                                           const Eigen::Vector3d& camera_in_body,
                                                           double orientation_sigma_rad) {
  const NedPose n = BodyPoseNed(pose, camera_in_body);
  mavlink::VisionPositionEstimate m;
  m.usec = static_cast<uint64_t>(pose.utime);
  m.x = static_cast<float>(n.position_ned_m.x());
  m.y = static_cast<float>(n.position_ned_m.y());
  m.z = static_cast<float>(n.position_ned_m.z());
  m.roll = static_cast<float>(n.roll_rad);
  m.pitch = static_cast<float>(n.pitch_rad);
  m.yaw = static_cast<float>(n.yaw_rad);
  FillCovariance(m.covariance, pose.position_sigma_m, orientation_sigma_rad);
  m.reset_counter = static_cast<uint8_t>(pose.reset_counter & 0xFF);
  return m;
}

mavlink::Odometry MakeOdometry(const VisionPose& pose, const Eigen::Vector3d& camera_in_body,
                               double orientation_sigma_rad) {
  const NedPose n = BodyPoseNed(pose, camera_in_body);
  mavlink::Odometry m;
  m.time_usec = static_cast<uint64_t>(pose.utime);
  m.x = static_cast<float>(n.position_ned_m.x());
  m.y = static_cast<float>(n.position_ned_m.y());
  m.z = static_cast<float>(n.position_ned_m.z());
  m.q[0] = static_cast<float>(n.ned_from_frd.w());
  m.q[1] = static_cast<float>(n.ned_from_frd.x());
  m.q[2] = static_cast<float>(n.ned_from_frd.y());
  m.q[3] = static_cast<float>(n.ned_from_frd.z());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.vx = m.vy = m.vz = m.rollspeed = m.pitchspeed = m.yawspeed = nan;
  FillCovariance(m.pose_covariance, pose.position_sigma_m, orientation_sigma_rad);
  for (float& c : m.velocity_covariance) c = 0;
  m.velocity_covariance[0] = nan;
  m.frame_id = 1;         // MAV_FRAME_LOCAL_NED
  m.child_frame_id = 12;  // MAV_FRAME_BODY_FRD
  m.reset_counter = static_cast<uint8_t>(pose.reset_counter & 0xFF);
  m.estimator_type = 2;   // MAV_ESTIMATOR_TYPE_VISION
  m.quality = pose.tracking_state == 3 ? 50 : 100;  // relocalized: lower confidence
  return m;
}

void AutopilotState::Apply(const mavlink::Frame& f) {
  ++frames;
  switch (f.msgid) {
    case mavlink::kHeartbeat: heartbeat = mavlink::Heartbeat::Unpack(f.payload); break;
    case mavlink::kSysStatus: sys_status = mavlink::SysStatus::Unpack(f.payload); break;
    case mavlink::kAttitude: attitude = mavlink::Attitude::Unpack(f.payload); break;
    case mavlink::kLocalPositionNed: local_position = mavlink::LocalPositionNed::Unpack(f.payload); break;
    case mavlink::kDistanceSensor: {
      const mavlink::DistanceSensor d = mavlink::DistanceSensor::Unpack(f.payload);
      if (d.orientation == kRotationPitch270) distance = d;
      break;
    }
    case mavlink::kGpsRawInt: {
      gps = mavlink::GpsRawInt::Unpack(f.payload);
      if (!gps_origin && gps->fix_type >= 3) {
        const double alt = (gps->alt_ellipsoid != 0 ? gps->alt_ellipsoid : gps->alt) * 1e-3;
        gps_origin = Eigen::Vector3d(gps->lat * kDegE7, gps->lon * kDegE7, alt);
      }
      break;
    }
    default:
      --frames;
      break;
  }
}

}  // namespace evp::flight
