#include "evp/flight/trajectory.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace evp::flight {

TrapezoidProfile::TrapezoidProfile(double distance, double max_speed, double max_accel)
    : distance_(std::max(0.0, distance)), speed_(max_speed), accel_(max_accel) {
  assert(max_speed > 0 && max_accel > 0);
  // Triangle if the cruise speed cannot be reached.
  speed_ = std::min(speed_, std::sqrt(distance_ * accel_));
  t_accel_ = speed_ > 0 ? speed_ / accel_ : 0.0;
  const double d_accel = speed_ * t_accel_;  // both ramps together
  t_cruise_ = speed_ > 0 ? (distance_ - d_accel) / speed_ : 0.0;
  duration_ = 2 * t_accel_ + t_cruise_;
}

void TrapezoidProfile::Sample(double t, double* s, double* v, double* a) const {
  t = std::clamp(t, 0.0, duration_);
  if (t < t_accel_) {
    *a = accel_;
    *v = accel_ * t;
    *s = 0.5 * accel_ * t * t;
  } else if (t < t_accel_ + t_cruise_) {
    *a = 0;
    *v = speed_;
    *s = 0.5 * speed_ * t_accel_ + speed_ * (t - t_accel_);
  } else {
    const double r = duration_ - t;  // time left
    *a = r > 0 ? -accel_ : 0.0;
    *v = accel_ * r;
    *s = distance_ - 0.5 * accel_ * r * r;
  }
}

void Trajectory::AddLine(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double speed,
                         double accel) {
  const double d = (to - from).norm();
  if (d < 1e-6) return;
  Piece p;
  p.kind = Piece::kLine;
  p.from = from;
  p.to = to;
  p.profile = TrapezoidProfile(d, speed, accel);
  p.start_s = total_;
  total_ += p.duration();
  pieces_.push_back(p);
}

void Trajectory::AddArc(const Eigen::Vector3d& center, double radius, double start_rad,
                        double sweep_rad, double speed, double accel) {
  if (radius <= 0 || std::abs(sweep_rad) < 1e-9) return;
  Piece p;
  p.kind = Piece::kArc;
  p.center = center;
  p.radius = radius;
  p.start_rad = start_rad;
  p.sweep_rad = sweep_rad;
  // Keep the centripetal acceleration within `accel` as well.
  const double v = std::min(speed, std::sqrt(accel * radius));
  p.profile = TrapezoidProfile(std::abs(sweep_rad) * radius, v, accel);
  p.start_s = total_;
  total_ += p.duration();
  pieces_.push_back(p);
}

void Trajectory::AddHold(const Eigen::Vector3d& at, double duration_s) {
  if (duration_s <= 0) return;
  Piece p;
  p.kind = Piece::kHold;
  p.from = p.to = at;
  p.hold_s = duration_s;
  p.start_s = total_;
  total_ += duration_s;
  pieces_.push_back(p);
}

Eigen::Vector3d Trajectory::End() const {
  if (pieces_.empty()) return Eigen::Vector3d::Zero();
  return SamplePiece(pieces_.back(), pieces_.back().duration()).position_m;
}

Reference Trajectory::SamplePiece(const Piece& p, double t) const {
  Reference r;
  r.yaw_rad = yaw_rad_;
  if (p.kind == Piece::kHold) {
    r.position_m = p.from;
    return r;
  }
  double s, v, a;
  p.profile.Sample(t, &s, &v, &a);
  if (p.kind == Piece::kLine) {
    const Eigen::Vector3d dir = (p.to - p.from).normalized();
    r.position_m = p.from + s * dir;
    r.velocity_m_s = v * dir;
    r.accel_m_s2 = a * dir;
    return r;
  }
  const double sign = p.sweep_rad > 0 ? 1.0 : -1.0;
  const double th = p.start_rad + sign * s / p.radius;
  const Eigen::Vector3d radial(std::cos(th), std::sin(th), 0);
  const Eigen::Vector3d tangent = sign * Eigen::Vector3d(-std::sin(th), std::cos(th), 0);
  r.position_m = p.center + p.radius * radial;
  r.velocity_m_s = v * tangent;
  r.accel_m_s2 = a * tangent - (v * v / p.radius) * radial;
  return r;
}

Reference Trajectory::Sample(double t) const {
  assert(!pieces_.empty());
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), t,
                             [](double x, const Piece& p) { return x < p.start_s; });
  const Piece& p = it == pieces_.begin() ? pieces_.front() : *(it - 1);
  return SamplePiece(p, t - p.start_s);
}

TrajectoryPlayer::TrajectoryPlayer(Trajectory trajectory, double brake_accel_m_s2)
    : trajectory_(std::move(trajectory)), brake_accel_(brake_accel_m_s2) {
  if (!trajectory_.empty()) current_ = trajectory_.Sample(0);
}

void TrajectoryPlayer::Brake() {
  if (target_rate_ <= 0) return;
  target_rate_ = 0;
  const double v = current_.velocity_m_s.norm();
  ramp_per_s_ = 1.0 / std::max(0.3, v / brake_accel_);
}

void TrajectoryPlayer::Go() {
  if (target_rate_ >= 1) return;
  target_rate_ = 1;
  const double v = trajectory_.empty() ? 0.0 : trajectory_.Sample(tau_).velocity_m_s.norm();
  ramp_per_s_ = 1.0 / std::max(0.3, v / brake_accel_);
}

Reference TrajectoryPlayer::Step(double dt_s) {
  if (trajectory_.empty()) return current_;
  const double old_rate = rate_;
  if (rate_ < target_rate_) rate_ = std::min(target_rate_, rate_ + ramp_per_s_ * dt_s);
  if (rate_ > target_rate_) rate_ = std::max(target_rate_, rate_ - ramp_per_s_ * dt_s);
  const double rate_dot = (rate_ - old_rate) / dt_s;
  tau_ = std::min(trajectory_.duration(), tau_ + rate_ * dt_s);
  Reference r = trajectory_.Sample(tau_);
  if (done()) {
    r.velocity_m_s.setZero();
    r.accel_m_s2.setZero();
  }
  r.accel_m_s2 = rate_ * rate_ * r.accel_m_s2 + rate_dot * r.velocity_m_s;
  r.velocity_m_s *= rate_;
  current_ = r;
  return r;
}

}  // namespace evp::flight
