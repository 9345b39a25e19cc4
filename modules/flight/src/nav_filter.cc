#include "evp/flight/nav_filter.h"

#include <algorithm>
#include <cmath>

#include "evp/common/options.h"

namespace evp::flight {

void NavFilterOptions::Check() const {
  EVP_CONFIG_CHECK(accel_noise_m_s2 > 0, "nav.accel_noise_m_s2 must be > 0");
  EVP_CONFIG_CHECK(accel_bias_walk_m_s2_sqrt_s >= 0 && accel_bias_sigma_m_s2 >= 0,
                   "nav accelerometer bias noise must be >= 0");
  EVP_CONFIG_CHECK(gps_sigma_m > 0 && vision_sigma_m > 0 && baro_sigma_m > 0 && range_sigma_m > 0,
                   "nav sigmas must be > 0");
  EVP_CONFIG_CHECK(history_s > 0 && history_s <= 10, "nav.history_s in (0, 10]");
}

NavFilter::NavFilter(const NavFilterOptions& options) : options_(options) {
  const double b2 = options_.accel_bias_sigma_m_s2 * options_.accel_bias_sigma_m_s2;
  for (int i = 0; i < 3; ++i) {
    x_[i].setZero();
    p_[i] = Eigen::Vector3d(0.01, 0.01, b2).asDiagonal();
  }
  Reset(Eigen::Vector3d::Zero(), 0);
}

void NavFilter::Reset(const Eigen::Vector3d& position_m, int64_t utime) {
  for (int i = 0; i < 3; ++i) {
    x_[i](0) = position_m(i);
    x_[i](1) = 0;
    const double pb = p_[i](2, 2);
    p_[i] = Eigen::Vector3d(0.01, 0.01, pb).asDiagonal();
  }
  history_.clear();
  history_.emplace_back(utime, position_m);
}

void NavFilter::ZeroVelocityUpdate(const Eigen::Vector3d& a, double dt, int64_t utime) {
  Predict(a, dt, utime);
  const double r = 0.01 * 0.01;
  for (int i = 0; i < 3; ++i) {
    const double innovation = 0.0 - x_[i](1);
    const double s = p_[i](1, 1) + r;
    const Eigen::Vector3d k = p_[i].col(1) / s;
    x_[i] += k * innovation;
    p_[i] -= k * p_[i].row(1);
  }
}

void NavFilter::Predict(const Eigen::Vector3d& a, double dt, int64_t utime) {
  Eigen::Matrix3d f;
  f << 1, dt, -0.5 * dt * dt, 0, 1, -dt, 0, 0, 1;
  const Eigen::Vector3d gvec(0.5 * dt * dt, dt, 0);
  const double q = options_.accel_noise_m_s2 * options_.accel_noise_m_s2;
  const double qb = options_.accel_bias_walk_m_s2_sqrt_s * options_.accel_bias_walk_m_s2_sqrt_s * dt;
  for (int i = 0; i < 3; ++i) {
    x_[i] = f * x_[i] + gvec * a(i);
    p_[i] = f * p_[i] * f.transpose() + gvec * gvec.transpose() * q;
    p_[i](2, 2) += qb;
  }
  history_.emplace_back(utime, position());
  const int64_t keep_us = static_cast<int64_t>(options_.history_s * 1e6);
  while (history_.size() > 2 && history_.front().first < utime - keep_us) history_.pop_front();
}

Eigen::Vector3d NavFilter::PositionAt(int64_t utime) const {
  if (history_.empty() || utime >= history_.back().first) return position();
  auto it = std::lower_bound(history_.begin(), history_.end(), utime,
                             [](const auto& h, int64_t t) { return h.first < t; });
  if (it == history_.end()) return position();
  return it->second;
}

void NavFilter::UpdateAxis(int axis, double z, double sigma, int64_t measured_utime) {
  const double predicted = PositionAt(measured_utime)(axis);
  const double innovation = z - predicted;
  Eigen::Matrix3d& p = p_[axis];
  const double s = p(0, 0) + sigma * sigma;
  const Eigen::Vector3d k = p.col(0) / s;
  x_[axis] += k * innovation;
  p -= k * p.row(0);
  // The correction applies to the recorded past as well, so that the next delayed fix is
  // compared with the corrected estimate.
  for (auto& h : history_) h.second(axis) += k(0) * innovation;
}

void NavFilter::Shift(const Eigen::Vector3d& offset) {
  for (int i = 0; i < 3; ++i) x_[i](0) += offset(i);
  for (auto& h : history_) h.second += offset;
}

Eigen::Vector3d NavFilter::position_sigma() const {
  return Eigen::Vector3d(std::sqrt(p_[0](0, 0)), std::sqrt(p_[1](0, 0)), std::sqrt(p_[2](0, 0)));
}

}  // namespace evp::flight
