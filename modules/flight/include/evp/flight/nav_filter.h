#pragma once
/// Navigation filter: three independent Kalman filters (position, velocity and accelerometer
/// bias per world axis) driven by the IMU specific force rotated to the world, corrected
/// by position fixes (GPS or the visual estimate), barometer and range. Fixes taken in the past
/// (a pose computed from an image some 100 ms ago) are compared with the filter's own
/// estimate at that time, kept in a short history.

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <utility>

namespace evp::flight {

struct NavFilterOptions {
  double accel_noise_m_s2 = 0.5;    ///< process noise of the acceleration input, 1 sigma
  double accel_bias_walk_m_s2_sqrt_s = 0.01;  ///< process noise of the bias state
  double accel_bias_sigma_m_s2 = 0.1;  ///< initial uncertainty of the bias
  double gps_sigma_m = 0.6;         ///< GPS position fix, 1 sigma (horizontal and vertical)
  double vision_sigma_m = 0.05;     ///< visual position, 1 sigma, when the pose gives none
  double baro_sigma_m = 0.5;
  double range_sigma_m = 0.05;
  double history_s = 2.0;           ///< how far back delayed fixes may refer
  template <class V>
  void Fields(V& v) {
    v("accel_noise_m_s2", accel_noise_m_s2, "m/s^2");
    v("accel_bias_walk_m_s2_sqrt_s", accel_bias_walk_m_s2_sqrt_s, "m/s^2/sqrt(s)");
    v("accel_bias_sigma_m_s2", accel_bias_sigma_m_s2, "m/s^2");
    v("gps_sigma_m", gps_sigma_m, "m");
    v("vision_sigma_m", vision_sigma_m, "m");
    v("baro_sigma_m", baro_sigma_m, "m");
    v("range_sigma_m", range_sigma_m, "m");
    v("history_s", history_s, "s");
  }
  void Check() const;
};

class NavFilter {
 public:
  explicit NavFilter(const NavFilterOptions& options);
  /// Sets the state (at rest at `position_m`, bias kept) and clears the history.
  void Reset(const Eigen::Vector3d& position_m, int64_t utime);
  /// At rest (on the ground): zero velocity, position kept; the bias is learnt from the
  /// accelerometer reading `accel_world_m_s2` (which should be zero).
  void ZeroVelocityUpdate(const Eigen::Vector3d& accel_world_m_s2, double dt_s, int64_t utime);
  /// Propagates by dt_s with the world acceleration (specific force rotated to the world plus
  /// gravity) and records the estimate at `utime`.
  void Predict(const Eigen::Vector3d& accel_world_m_s2, double dt_s, int64_t utime);
  /// Corrects `axis` (0 x, 1 y, 2 z) with a position measured at `measured_utime`.
  void UpdateAxis(int axis, double measured_m, double sigma_m, int64_t measured_utime);
  /// Position the filter estimated at `utime` (nearest recorded; the current one if newer).
  Eigen::Vector3d PositionAt(int64_t utime) const;
  /// Adds `offset` to the position (and to its history): a change of reference, not motion.
  void Shift(const Eigen::Vector3d& offset);

  Eigen::Vector3d position() const { return Eigen::Vector3d(x_[0](0), x_[1](0), x_[2](0)); }
  Eigen::Vector3d velocity() const { return Eigen::Vector3d(x_[0](1), x_[1](1), x_[2](1)); }
  Eigen::Vector3d accel_bias() const { return Eigen::Vector3d(x_[0](2), x_[1](2), x_[2](2)); }
  /// 1-sigma position uncertainty per axis, metres.
  Eigen::Vector3d position_sigma() const;

 private:
  NavFilterOptions options_;
  Eigen::Vector3d x_[3];  // per axis: position, velocity, accelerometer bias
  Eigen::Matrix3d p_[3];
  std::deque<std::pair<int64_t, Eigen::Vector3d>> history_;
};

}  // namespace evp::flight
