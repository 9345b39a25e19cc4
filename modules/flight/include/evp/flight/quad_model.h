#pragma once
/// Rigid-body model of an X-configuration quadcopter: four rotors with thrust and drag torque
/// proportional to the squared rotor speed, first-order motor lag, linear aerodynamic drag
/// relative to the air, flat ground at z = 0. Frames: world ENU (z up), body FLU.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <vector>

namespace evp::flight {

/// Physical parameters of the vehicle.
struct QuadOptions {
  double mass_kg = 1.5;                                  ///< take-off mass
  std::vector<double> inertia_kg_m2 = {0.029, 0.029, 0.055};  ///< body principal moments (x, y, z)
  double arm_length_m = 0.225;                           ///< centre to rotor axis
  double thrust_coeff_n_s2 = 1.0e-5;                     ///< thrust = k * omega^2, N/(rad/s)^2
  double drag_torque_coeff_nm_s2 = 1.6e-7;               ///< yaw torque = k * omega^2, N m/(rad/s)^2
  double motor_time_constant_s = 0.02;                   ///< first-order lag of rotor speed
  double max_rotor_speed_rad_s = 1100.0;                 ///< saturation of each rotor
  std::vector<double> linear_drag_n_s_m = {0.25, 0.25, 0.35};  ///< body-axis drag, N per m/s of airspeed
  double angular_drag_nm_s = 0.002;                      ///< rotational damping, N m per rad/s
  double gravity_m_s2 = 9.81;

  template <class V>
  void Fields(V& v) {
    v("mass_kg", mass_kg, "kg");
    v("inertia_kg_m2", inertia_kg_m2, "kg m^2, body x y z");
    v("arm_length_m", arm_length_m, "m");
    v("thrust_coeff_n_s2", thrust_coeff_n_s2, "N/(rad/s)^2");
    v("drag_torque_coeff_nm_s2", drag_torque_coeff_nm_s2, "N m/(rad/s)^2");
    v("motor_time_constant_s", motor_time_constant_s, "s");
    v("max_rotor_speed_rad_s", max_rotor_speed_rad_s, "rad/s");
    v("linear_drag_n_s_m", linear_drag_n_s_m, "N/(m/s), body x y z");
    v("angular_drag_nm_s", angular_drag_nm_s, "N m/(rad/s)");
    v("gravity_m_s2", gravity_m_s2, "m/s^2");
  }
  void Check() const;

  Eigen::Vector3d Inertia() const;
  Eigen::Vector3d LinearDrag() const;
};

/// The true state of the vehicle.
struct QuadState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();        ///< body origin, world
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();      ///< world
  Eigen::Quaterniond world_from_body = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_rate_rad_s = Eigen::Vector3d::Zero();  ///< body
  Eigen::Vector4d rotor_speed_rad_s = Eigen::Vector4d::Zero();
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();  ///< world acceleration of the last step
  bool on_ground = true;
};

/// Rotor geometry and the allocation matrix [thrust, tau_x, tau_y, tau_z] = A * omega^2.
/// Rotors: 0 front-left, 1 rear-left, 2 rear-right, 3 front-right; 0 and 2 turn one way, 1 and
/// 3 the other.
struct RotorLayout {
  std::array<Eigen::Vector3d, 4> position_in_body;
  std::array<double, 4> yaw_sign;
  Eigen::Matrix4d allocation;  ///< maps squared rotor speeds to thrust and body torques
};
RotorLayout MakeRotorLayout(const QuadOptions& options);

/// Integrates the rigid body with classical RK4 over fixed steps. Deterministic, no state but
/// the vehicle's.
class QuadModel {
 public:
  explicit QuadModel(const QuadOptions& options);

  /// Advances by dt_s with rotor speed commands (rad/s, clamped to [0, max]) in air moving at
  /// wind_m_s (world). Handles ground contact at z = 0.
  void Step(const Eigen::Vector4d& rotor_cmd_rad_s, const Eigen::Vector3d& wind_m_s, double dt_s);

  const QuadState& state() const { return state_; }
  QuadState& mutable_state() { return state_; }
  const QuadOptions& options() const { return options_; }
  const RotorLayout& layout() const { return layout_; }
  /// Total rotor thrust now, N.
  double Thrust() const;
  /// Specific force in the body frame (what an accelerometer measures), m/s^2.
  Eigen::Vector3d SpecificForceBody() const;

 private:
  struct Deriv {
    Eigen::Vector3d dp, dv, dw;
    Eigen::Vector4d dq;  // w x y z
    Eigen::Vector4d drotor;
  };
  Deriv Derivative(const QuadState& s, const Eigen::Vector4d& cmd,
                   const Eigen::Vector3d& wind) const;
  QuadState Advance(const QuadState& s, const Deriv& d, double h) const;

  QuadOptions options_;
  RotorLayout layout_;
  Eigen::Vector3d inertia_;
  Eigen::Vector3d drag_;
  QuadState state_;
};

}  // namespace evp::flight
