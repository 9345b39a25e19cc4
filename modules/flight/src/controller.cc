#include "evp/flight/controller.h"

#include <algorithm>
#include <cmath>

#include "evp/common/options.h"

namespace evp::flight {

namespace {
Eigen::Vector2d ClampNorm(const Eigen::Vector2d& v, double max) {
  const double n = v.norm();
  return n > max ? Eigen::Vector2d(v * (max / n)) : v;
}
}  // namespace

void ControllerOptions::Check() const {
  for (double g : {pos_gain_xy_1_s, pos_gain_z_1_s, vel_gain_xy_1_s, vel_gain_z_1_s,
                   att_gain_rp_1_s, att_gain_yaw_1_s, rate_gain_rp_1_s, rate_gain_yaw_1_s}) {
    EVP_CONFIG_CHECK(g > 0, "controller gains must be > 0");
  }
  for (double g : {vel_int_xy_1_s2, vel_int_z_1_s2, rate_int_rp_1_s2, rate_int_yaw_1_s2,
                   max_int_accel_m_s2, max_rate_int_rad_s2}) {
    EVP_CONFIG_CHECK(g >= 0, "controller integral gains and bounds must be >= 0");
  }
  for (double l : {max_speed_xy_m_s, max_climb_m_s, max_descent_m_s, max_accel_xy_m_s2,
                   max_accel_z_m_s2, max_rate_rp_rad_s, max_rate_yaw_rad_s}) {
    EVP_CONFIG_CHECK(l > 0, "controller limits must be > 0");
  }
  EVP_CONFIG_CHECK(max_tilt_deg > 0 && max_tilt_deg < 80, "controller.max_tilt_deg in (0, 80)");
}

Controller::Controller(const ControllerOptions& options, const QuadOptions& quad)
    : options_(options), quad_(quad), layout_(MakeRotorLayout(quad)) {
  mixer_ = layout_.allocation.inverse();
}

void Controller::Reset() {
  vel_int_.setZero();
  rate_int_.setZero();
}

Eigen::Vector4d Controller::Update(const NavState& nav, const Reference& ref, ControlMode mode,
                                   double dt) {
  const ControllerOptions& o = options_;
  const double g = quad_.gravity_m_s2;

  // Position -> velocity setpoint (feed-forward plus correction), limited.
  const Eigen::Vector3d pos_err = ref.position_m - nav.position_m;
  Eigen::Vector3d vel_sp;
  vel_sp.head<2>() =
      ClampNorm(ref.velocity_m_s.head<2>() + o.pos_gain_xy_1_s * pos_err.head<2>(), o.max_speed_xy_m_s);
  vel_sp.z() = std::clamp(ref.velocity_m_s.z() + o.pos_gain_z_1_s * pos_err.z(), -o.max_descent_m_s,
                          o.max_climb_m_s);

  // Velocity -> acceleration (PI), limited; integrators clamped.
  if (mode == ControlMode::kVelocityHold) vel_sp.head<2>().setZero();
  const Eigen::Vector3d vel_err = vel_sp - nav.velocity_m_s;
  Eigen::Vector3d accel;
  if (mode == ControlMode::kPosition) {
    vel_int_.head<2>() += o.vel_int_xy_1_s2 * vel_err.head<2>() * dt;
    vel_int_.head<2>() = ClampNorm(vel_int_.head<2>(), o.max_int_accel_m_s2);
    accel.head<2>() = ClampNorm(ref.accel_m_s2.head<2>() + o.vel_gain_xy_1_s * vel_err.head<2>() +
                                    vel_int_.head<2>(),
                                o.max_accel_xy_m_s2);
  } else if (mode == ControlMode::kVelocityHold) {
    accel.head<2>() = ClampNorm(o.vel_gain_xy_1_s * vel_err.head<2>(), o.max_accel_xy_m_s2);
  } else {
    accel.head<2>().setZero();  // no horizontal information: stay level
  }
  vel_int_.z() = std::clamp(vel_int_.z() + o.vel_int_z_1_s2 * vel_err.z() * dt,
                            -o.max_int_accel_m_s2, o.max_int_accel_m_s2);
  accel.z() = std::clamp(ref.accel_m_s2.z() + o.vel_gain_z_1_s * vel_err.z() + vel_int_.z(),
                         -o.max_accel_z_m_s2, o.max_accel_z_m_s2);

  // Acceleration -> thrust vector, tilt limited.
  Eigen::Vector3d f = quad_.mass_kg * (accel + Eigen::Vector3d(0, 0, g));
  f.z() = std::max(f.z(), 0.1 * quad_.mass_kg * g);
  const double max_h = f.z() * std::tan(o.max_tilt_deg * M_PI / 180.0);
  f.head<2>() = ClampNorm(f.head<2>(), max_h);
  const Eigen::Vector3d zb = f.normalized();
  const Eigen::Vector3d xc(std::cos(ref.yaw_rad), std::sin(ref.yaw_rad), 0);
  const Eigen::Vector3d yb = zb.cross(xc).normalized();
  const Eigen::Vector3d xb = yb.cross(zb);
  Eigen::Matrix3d r_des;
  r_des << xb, yb, zb;
  const Eigen::Quaterniond q_des(r_des);
  const Eigen::Matrix3d r = nav.world_from_body.toRotationMatrix();
  thrust_n_ = std::max(0.0, f.dot(r.col(2)));

  // Attitude -> body rates.
  Eigen::Quaterniond q_err = nav.world_from_body.conjugate() * q_des;
  if (q_err.w() < 0) q_err.coeffs() *= -1;
  const Eigen::Vector3d e = 2.0 * q_err.vec();
  Eigen::Vector3d rate_sp(o.att_gain_rp_1_s * e.x(), o.att_gain_rp_1_s * e.y(),
                          o.att_gain_yaw_1_s * e.z());
  rate_sp.head<2>() = ClampNorm(rate_sp.head<2>(), o.max_rate_rp_rad_s);
  rate_sp.z() = std::clamp(rate_sp.z(), -o.max_rate_yaw_rad_s, o.max_rate_yaw_rad_s);

  // Rates -> torques (PI plus gyroscopic compensation).
  const Eigen::Vector3d rate_err = rate_sp - nav.rate_rad_s;
  const Eigen::Vector3d ki(o.rate_int_rp_1_s2, o.rate_int_rp_1_s2, o.rate_int_yaw_1_s2);
  const Eigen::Vector3d kp(o.rate_gain_rp_1_s, o.rate_gain_rp_1_s, o.rate_gain_yaw_1_s);
  rate_int_ = (rate_int_ + ki.cwiseProduct(rate_err) * dt)
                  .cwiseMax(-o.max_rate_int_rad_s2)
                  .cwiseMin(o.max_rate_int_rad_s2);
  const Eigen::Vector3d inertia = quad_.Inertia();
  const Eigen::Vector3d torque =
      inertia.cwiseProduct(kp.cwiseProduct(rate_err) + rate_int_) +
      nav.rate_rad_s.cross(inertia.cwiseProduct(nav.rate_rad_s));

  // Mixing: squared rotor speeds from thrust and torques; on saturation, keep roll/pitch and
  // thrust, give up yaw first.
  const double u_max = quad_.max_rotor_speed_rad_s * quad_.max_rotor_speed_rad_s;
  Eigen::Vector4d wrench(thrust_n_, torque.x(), torque.y(), torque.z());
  Eigen::Vector4d u = mixer_ * wrench;
  if (u.maxCoeff() > u_max || u.minCoeff() < 0) {
    wrench(3) = 0;
    u = mixer_ * wrench;
  }
  u = u.cwiseMax(0.0).cwiseMin(u_max);
  return u.cwiseSqrt();
}

}  // namespace evp::flight
