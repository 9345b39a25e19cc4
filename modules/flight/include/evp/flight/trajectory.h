#pragma once
/// Time-parameterised reference trajectories built from straight lines, circular arcs and
/// holds, each with a trapezoidal speed profile (accelerate, cruise, decelerate to rest), and a
/// player that can slow the reference to a stop and start it again smoothly (pause/resume).

#include <Eigen/Core>

#include <vector>

namespace evp::flight {

/// What the controller tracks at one instant. World ENU.
struct Reference {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();  ///< feed-forward
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();    ///< feed-forward
  double yaw_rad = 0.0;                                    ///< heading of body x from east
};

/// Distance covered from rest to rest under speed and acceleration limits.
class TrapezoidProfile {
 public:
  TrapezoidProfile() = default;
  TrapezoidProfile(double distance, double max_speed, double max_accel);
  double duration() const { return duration_; }
  /// Distance, speed and acceleration along the path at time t (clamped to [0, duration]).
  void Sample(double t, double* s, double* v, double* a) const;

 private:
  double distance_ = 0, speed_ = 0, accel_ = 1, t_accel_ = 0, t_cruise_ = 0, duration_ = 0;
};

/// A sequence of pieces flown one after the other, all at one heading.
class Trajectory {
 public:
  explicit Trajectory(double yaw_rad = 0.0) : yaw_rad_(yaw_rad) {}
  /// A straight line from `from` to `to`, at most `speed`, starting and ending at rest.
  void AddLine(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double speed, double accel);
  /// An arc of `sweep_rad` (>0 counter-clockwise seen from above) on the horizontal circle
  /// around `center` (its z is the altitude), starting at angle `start_rad` from east.
  void AddArc(const Eigen::Vector3d& center, double radius, double start_rad, double sweep_rad,
              double speed, double accel);
  /// Stay at `at` for `duration_s`.
  void AddHold(const Eigen::Vector3d& at, double duration_s);

  double duration() const { return total_; }
  bool empty() const { return pieces_.empty(); }
  /// The reference at time t from the start (held at the end after duration()).
  Reference Sample(double t) const;
  Eigen::Vector3d End() const;
  double yaw_rad() const { return yaw_rad_; }

 private:
  struct Piece {
    enum Kind { kLine, kArc, kHold } kind = kHold;
    Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double radius = 0, start_rad = 0, sweep_rad = 0, hold_s = 0;
    TrapezoidProfile profile;
    double start_s = 0;
    double duration() const { return kind == kHold ? hold_s : profile.duration(); }
  };
  Reference SamplePiece(const Piece& p, double t) const;
  double yaw_rad_;
  std::vector<Piece> pieces_;
  double total_ = 0;
};

/// Plays a trajectory in simulation time with a time-scaling rate in [0, 1]: Brake() ramps
/// the rate to 0 (the reference decelerates along the path and stops), Go() ramps it back.
class TrajectoryPlayer {
 public:
  TrajectoryPlayer() = default;
  TrajectoryPlayer(Trajectory trajectory, double brake_accel_m_s2);
  /// Advances by dt_s and returns the reference now.
  Reference Step(double dt_s);
  void Brake();
  void Go();
  /// True once the trajectory is played to its end.
  bool done() const { return tau_ >= trajectory_.duration(); }
  /// True when braking finished (reference at rest).
  bool stopped() const { return rate_ <= 0.0 && target_rate_ <= 0.0; }
  const Trajectory& trajectory() const { return trajectory_; }
  /// Trajectory time reached so far, seconds.
  double tau() const { return tau_; }
  Reference current() const { return current_; }

 private:
  Trajectory trajectory_;
  double brake_accel_ = 2.0;
  double tau_ = 0, rate_ = 1, target_rate_ = 1, ramp_per_s_ = 1;
  Reference current_;
};

}  // namespace evp::flight
