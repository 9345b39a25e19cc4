#include "evp/flight/quad_model.h"

#include <algorithm>
#include <cmath>

#include "evp/common/options.h"

namespace evp::flight {

void QuadOptions::Check() const {
  EVP_CONFIG_CHECK(mass_kg > 0, "quad.mass_kg must be > 0");
  EVP_CONFIG_CHECK(inertia_kg_m2.size() == 3, "quad.inertia_kg_m2 needs 3 values");
  for (double i : inertia_kg_m2) EVP_CONFIG_CHECK(i > 0, "quad.inertia_kg_m2 must be > 0");
  EVP_CONFIG_CHECK(linear_drag_n_s_m.size() == 3, "quad.linear_drag_n_s_m needs 3 values");
  for (double d : linear_drag_n_s_m) EVP_CONFIG_CHECK(d >= 0, "quad.linear_drag_n_s_m must be >= 0");
  EVP_CONFIG_CHECK(arm_length_m > 0, "quad.arm_length_m must be > 0");
  EVP_CONFIG_CHECK(thrust_coeff_n_s2 > 0, "quad.thrust_coeff_n_s2 must be > 0");
  EVP_CONFIG_CHECK(drag_torque_coeff_nm_s2 > 0, "quad.drag_torque_coeff_nm_s2 must be > 0");
  EVP_CONFIG_CHECK(motor_time_constant_s > 0, "quad.motor_time_constant_s must be > 0");
  EVP_CONFIG_CHECK(angular_drag_nm_s >= 0, "quad.angular_drag_nm_s must be >= 0");
  EVP_CONFIG_CHECK(gravity_m_s2 > 0, "quad.gravity_m_s2 must be > 0");
  const double max_thrust =
      4 * thrust_coeff_n_s2 * max_rotor_speed_rad_s * max_rotor_speed_rad_s;
  EVP_CONFIG_CHECK(max_thrust > 1.3 * mass_kg * gravity_m_s2,
                   "quad: maximum thrust must exceed 1.3 x weight");
}

Eigen::Vector3d QuadOptions::Inertia() const {
  return Eigen::Vector3d(inertia_kg_m2[0], inertia_kg_m2[1], inertia_kg_m2[2]);
}
Eigen::Vector3d QuadOptions::LinearDrag() const {
  return Eigen::Vector3d(linear_drag_n_s_m[0], linear_drag_n_s_m[1], linear_drag_n_s_m[2]);
}

RotorLayout MakeRotorLayout(const QuadOptions& o) {
  RotorLayout l;
  const double angles_deg[4] = {45.0, 135.0, 225.0, 315.0};
  const double signs[4] = {1.0, -1.0, 1.0, -1.0};
  for (int i = 0; i < 4; ++i) {
    const double a = angles_deg[i] * M_PI / 180.0;
    l.position_in_body[i] = Eigen::Vector3d(o.arm_length_m * std::cos(a),
                                            o.arm_length_m * std::sin(a), 0.0);
    l.yaw_sign[i] = signs[i];
    const Eigen::Vector3d& r = l.position_in_body[i];
    l.allocation(0, i) = o.thrust_coeff_n_s2;
    l.allocation(1, i) = r.y() * o.thrust_coeff_n_s2;
    l.allocation(2, i) = -r.x() * o.thrust_coeff_n_s2;
    l.allocation(3, i) = signs[i] * o.drag_torque_coeff_nm_s2;
  }
  return l;
}

QuadModel::QuadModel(const QuadOptions& options)
    : options_(options),
      layout_(MakeRotorLayout(options)),
      inertia_(options.Inertia()),
      drag_(options.LinearDrag()) {}

double QuadModel::Thrust() const {
  return options_.thrust_coeff_n_s2 * state_.rotor_speed_rad_s.squaredNorm();
}

Eigen::Vector3d QuadModel::SpecificForceBody() const {
  const Eigen::Vector3d g(0, 0, -options_.gravity_m_s2);
  return state_.world_from_body.conjugate() * (state_.accel_m_s2 - g);
}

QuadModel::Deriv QuadModel::Derivative(const QuadState& s, const Eigen::Vector4d& cmd,
                                       const Eigen::Vector3d& wind) const {
  Deriv d;
  const Eigen::Vector4d u = s.rotor_speed_rad_s.cwiseProduct(s.rotor_speed_rad_s);
  const Eigen::Vector4d wrench = layout_.allocation * u;
  const Eigen::Matrix3d r = s.world_from_body.toRotationMatrix();
  const Eigen::Vector3d air_body = r.transpose() * (s.velocity_m_s - wind);
  const Eigen::Vector3d drag_world = r * (-drag_.cwiseProduct(air_body));
  const Eigen::Vector3d force =
      r.col(2) * wrench(0) + drag_world + Eigen::Vector3d(0, 0, -options_.mass_kg * options_.gravity_m_s2);
  d.dp = s.velocity_m_s;
  d.dv = force / options_.mass_kg;
  const Eigen::Vector3d& w = s.angular_rate_rad_s;
  const Eigen::Vector3d jw = inertia_.cwiseProduct(w);
  const Eigen::Vector3d torque =
      wrench.tail<3>() - w.cross(jw) - options_.angular_drag_nm_s * w;
  d.dw = torque.cwiseQuotient(inertia_);
  const Eigen::Quaterniond& q = s.world_from_body;
  const Eigen::Quaterniond qd = q * Eigen::Quaterniond(0, w.x(), w.y(), w.z());
  d.dq = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
  d.drotor = (cmd - s.rotor_speed_rad_s) / options_.motor_time_constant_s;
  return d;
}

QuadState QuadModel::Advance(const QuadState& s, const Deriv& d, double h) const {
  QuadState n = s;
  n.position_m += h * d.dp;
  n.velocity_m_s += h * d.dv;
  n.angular_rate_rad_s += h * d.dw;
  n.world_from_body = Eigen::Quaterniond(s.world_from_body.w() + h * d.dq(0),
                                         s.world_from_body.x() + h * d.dq(1),
                                         s.world_from_body.y() + h * d.dq(2),
                                         s.world_from_body.z() + h * d.dq(3));
  n.world_from_body.normalize();
  n.rotor_speed_rad_s += h * d.drotor;
  return n;
}

void QuadModel::Step(const Eigen::Vector4d& rotor_cmd_rad_s, const Eigen::Vector3d& wind_m_s,
                     double dt_s) {
  const Eigen::Vector4d cmd =
      rotor_cmd_rad_s.cwiseMax(0.0).cwiseMin(options_.max_rotor_speed_rad_s);
  const Eigen::Vector3d v0 = state_.velocity_m_s;
  const Deriv k1 = Derivative(state_, cmd, wind_m_s);
  if (state_.on_ground && k1.dv.z() <= 0.0) {
    // Resting on the ground: only the motors move.
    const double a = 1.0 - std::exp(-dt_s / options_.motor_time_constant_s);
    state_.rotor_speed_rad_s += a * (cmd - state_.rotor_speed_rad_s);
    state_.velocity_m_s.setZero();
    state_.angular_rate_rad_s.setZero();
    state_.accel_m_s2.setZero();
    return;
  }
  const Deriv k2 = Derivative(Advance(state_, k1, dt_s / 2), cmd, wind_m_s);
  const Deriv k3 = Derivative(Advance(state_, k2, dt_s / 2), cmd, wind_m_s);
  const Deriv k4 = Derivative(Advance(state_, k3, dt_s), cmd, wind_m_s);
  Deriv sum;
  sum.dp = (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp) / 6;
  sum.dv = (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv) / 6;
  sum.dw = (k1.dw + 2 * k2.dw + 2 * k3.dw + k4.dw) / 6;
  sum.dq = (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq) / 6;
  sum.drotor = (k1.drotor + 2 * k2.drotor + 2 * k3.drotor + k4.drotor) / 6;
  state_ = Advance(state_, sum, dt_s);
  state_.on_ground = false;
  state_.accel_m_s2 = (state_.velocity_m_s - v0) / dt_s;
  if (state_.position_m.z() <= 0.0) {
    // Touchdown on flat ground: stop, level the airframe keeping its heading.
    state_.position_m.z() = 0.0;
    state_.velocity_m_s.setZero();
    state_.angular_rate_rad_s.setZero();
    state_.accel_m_s2.setZero();
    const Eigen::Vector3d fwd = state_.world_from_body * Eigen::Vector3d::UnitX();
    const double yaw = std::atan2(fwd.y(), fwd.x());
    state_.world_from_body = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    state_.on_ground = true;
  }
}

}  // namespace evp::flight
