#pragma once
/// Cascaded multicopter controller: position (P) -> velocity (PI) -> acceleration and thrust
/// vector -> attitude (P on the quaternion error) -> body rates (PI) -> torques -> motor mixing
/// (inverse of the rotor allocation), each stage with its limits. Frames: world ENU, body FLU.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "evp/flight/quad_model.h"
#include "evp/flight/trajectory.h"

namespace evp::flight {

struct ControllerOptions {
  double pos_gain_xy_1_s = 1.0;      ///< horizontal position error -> velocity
  double pos_gain_z_1_s = 1.5;       ///< vertical position error -> velocity
  double vel_gain_xy_1_s = 3.5;      ///< horizontal velocity error -> acceleration
  double vel_int_xy_1_s2 = 0.4;      ///< integral of the horizontal velocity error
  double vel_gain_z_1_s = 4.5;
  double vel_int_z_1_s2 = 2.0;
  double max_int_accel_m_s2 = 2.0;   ///< anti-windup bound of the velocity integrators
  double max_speed_xy_m_s = 8.0;
  double max_climb_m_s = 3.0;
  double max_descent_m_s = 2.0;
  double max_accel_xy_m_s2 = 5.0;
  double max_accel_z_m_s2 = 4.0;
  double max_tilt_deg = 30.0;
  double att_gain_rp_1_s = 9.0;      ///< roll/pitch attitude error -> rate
  double att_gain_yaw_1_s = 3.0;
  double max_rate_rp_rad_s = 4.0;
  double max_rate_yaw_rad_s = 1.5;
  double rate_gain_rp_1_s = 25.0;    ///< rate error -> angular acceleration
  double rate_int_rp_1_s2 = 10.0;
  double rate_gain_yaw_1_s = 10.0;
  double rate_int_yaw_1_s2 = 2.0;
  double max_rate_int_rad_s2 = 5.0;  ///< anti-windup bound of the rate integrators

  template <class V>
  void Fields(V& v) {
    v("pos_gain_xy_1_s", pos_gain_xy_1_s, "1/s");
    v("pos_gain_z_1_s", pos_gain_z_1_s, "1/s");
    v("vel_gain_xy_1_s", vel_gain_xy_1_s, "1/s");
    v("vel_int_xy_1_s2", vel_int_xy_1_s2, "1/s^2");
    v("vel_gain_z_1_s", vel_gain_z_1_s, "1/s");
    v("vel_int_z_1_s2", vel_int_z_1_s2, "1/s^2");
    v("max_int_accel_m_s2", max_int_accel_m_s2, "m/s^2");
    v("max_speed_xy_m_s", max_speed_xy_m_s, "m/s");
    v("max_climb_m_s", max_climb_m_s, "m/s");
    v("max_descent_m_s", max_descent_m_s, "m/s");
    v("max_accel_xy_m_s2", max_accel_xy_m_s2, "m/s^2");
    v("max_accel_z_m_s2", max_accel_z_m_s2, "m/s^2");
    v("max_tilt_deg", max_tilt_deg, "deg");
    v("att_gain_rp_1_s", att_gain_rp_1_s, "1/s");
    v("att_gain_yaw_1_s", att_gain_yaw_1_s, "1/s");
    v("max_rate_rp_rad_s", max_rate_rp_rad_s, "rad/s");
    v("max_rate_yaw_rad_s", max_rate_yaw_rad_s, "rad/s");
    v("rate_gain_rp_1_s", rate_gain_rp_1_s, "1/s");
    v("rate_int_rp_1_s2", rate_int_rp_1_s2, "1/s^2");
    v("rate_gain_yaw_1_s", rate_gain_yaw_1_s, "1/s");
    v("rate_int_yaw_1_s2", rate_int_yaw_1_s2, "1/s^2");
    v("max_rate_int_rad_s2", max_rate_int_rad_s2, "rad/s^2");
  }
  void Check() const;
};

/// What the controller knows of the vehicle (from the navigation filter, or the truth).
struct NavState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();    ///< world
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();  ///< world
  Eigen::Quaterniond world_from_body = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rate_rad_s = Eigen::Vector3d::Zero();    ///< body
};

enum class ControlMode {
  kPosition,           ///< track the reference in 3-D
  kVelocityHold,       ///< no horizontal position: bring the (dead-reckoned) horizontal velocity
                       ///< to zero, track the reference z
  kLevelAltitudeHold,  ///< no horizontal information: level attitude, track the reference z only
};

/// The cascade. Holds only its integrators. One thread.
class Controller {
 public:
  Controller(const ControllerOptions& options, const QuadOptions& quad);
  /// One control step: rotor speed commands, rad/s.
  Eigen::Vector4d Update(const NavState& nav, const Reference& ref, ControlMode mode, double dt_s);
  /// Clears the integrators (on arming).
  void Reset();
  /// Collective thrust of the last step, N.
  double thrust_n() const { return thrust_n_; }

 private:
  ControllerOptions options_;
  QuadOptions quad_;
  RotorLayout layout_;
  Eigen::Matrix4d mixer_;  // inverse allocation
  Eigen::Vector3d vel_int_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_int_ = Eigen::Vector3d::Zero();
  double thrust_n_ = 0;
};

}  // namespace evp::flight
