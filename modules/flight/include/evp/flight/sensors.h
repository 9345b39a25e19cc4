#pragma once
/// Sensor models of the simulated drone: IMU (white noise + bias random walk), barometer
/// (noise + drift), downward range sensor (height above flat ground along body -z), GPS
/// (noise, random outages, denial window, WGS84 lat/lon from an origin) and battery.
/// All draw from one seeded generator in a fixed order: deterministic for a seed.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <random>
#include <vector>

#include "evp/flight/quad_model.h"

namespace evp::flight {

struct ImuOptions {
  double accel_noise_m_s2 = 0.05;        ///< white noise per sample, 1 sigma
  double gyro_noise_rad_s = 0.003;       ///< white noise per sample, 1 sigma
  double accel_bias_walk_m_s2_sqrt_s = 0.002;  ///< bias random walk, per sqrt(second)
  double gyro_bias_walk_rad_s_sqrt_s = 0.0002; ///< bias random walk, per sqrt(second)
  double accel_bias_initial_m_s2 = 0.05; ///< 1 sigma of the turn-on bias
  double gyro_bias_initial_rad_s = 0.002;///< 1 sigma of the turn-on bias
  template <class V>
  void Fields(V& v) {
    v("accel_noise_m_s2", accel_noise_m_s2, "m/s^2");
    v("gyro_noise_rad_s", gyro_noise_rad_s, "rad/s");
    v("accel_bias_walk_m_s2_sqrt_s", accel_bias_walk_m_s2_sqrt_s, "m/s^2/sqrt(s)");
    v("gyro_bias_walk_rad_s_sqrt_s", gyro_bias_walk_rad_s_sqrt_s, "rad/s/sqrt(s)");
    v("accel_bias_initial_m_s2", accel_bias_initial_m_s2, "m/s^2");
    v("gyro_bias_initial_rad_s", gyro_bias_initial_rad_s, "rad/s");
  }
  void Check() const;
};

struct BaroOptions {
  double rate_hz = 50.0;
  double noise_m = 0.1;                 ///< white noise, 1 sigma
  double drift_m_sqrt_s = 0.005;        ///< random walk of the offset, per sqrt(second)
  template <class V>
  void Fields(V& v) {
    v("rate_hz", rate_hz, "Hz");
    v("noise_m", noise_m, "m");
    v("drift_m_sqrt_s", drift_m_sqrt_s, "m/sqrt(s)");
  }
  void Check() const;
};

struct RangeOptions {
  double rate_hz = 50.0;
  double noise_m = 0.02;    ///< 1 sigma
  double min_m = 0.05;      ///< closer readings are invalid
  double max_m = 40.0;      ///< farther readings are invalid
  double max_tilt_deg = 45; ///< beyond this tilt the beam misses: invalid
  template <class V>
  void Fields(V& v) {
    v("rate_hz", rate_hz, "Hz");
    v("noise_m", noise_m, "m");
    v("min_m", min_m, "m");
    v("max_m", max_m, "m");
    v("max_tilt_deg", max_tilt_deg, "deg");
  }
  void Check() const;
};

struct GpsOptions {
  double rate_hz = 10.0;
  double noise_horizontal_m = 0.3;      ///< white noise, 1 sigma
  double noise_vertical_m = 0.5;
  double drift_sigma_m = 0.5;           ///< slowly wandering error (Gauss-Markov), 1 sigma
  double drift_time_constant_s = 60.0;
  double velocity_noise_m_s = 0.1;
  bool denied = false;                  ///< receiver jammed from the start
  double denied_from_s = -1.0;          ///< denial window start, s after start (<0: none)
  double denied_until_s = -1.0;         ///< denial window end (<0: to the end)
  double outage_rate_per_min = 0.0;     ///< random outages (no fix), mean starts per minute
  double outage_duration_s = 3.0;       ///< duration of each random outage
  double origin_lat_deg = 52.0;         ///< WGS84 position of the world origin (take-off)
  double origin_lon_deg = 5.0;
  double origin_alt_m = 10.0;           ///< ellipsoid height of the take-off point
  int satellites = 12;
  template <class V>
  void Fields(V& v) {
    v("rate_hz", rate_hz, "Hz");
    v("noise_horizontal_m", noise_horizontal_m, "m");
    v("noise_vertical_m", noise_vertical_m, "m");
    v("drift_sigma_m", drift_sigma_m, "m");
    v("drift_time_constant_s", drift_time_constant_s, "s");
    v("velocity_noise_m_s", velocity_noise_m_s, "m/s");
    v("denied", denied, "");
    v("denied_from_s", denied_from_s, "s");
    v("denied_until_s", denied_until_s, "s");
    v("outage_rate_per_min", outage_rate_per_min, "1/min");
    v("outage_duration_s", outage_duration_s, "s");
    v("origin_lat_deg", origin_lat_deg, "deg");
    v("origin_lon_deg", origin_lon_deg, "deg");
    v("origin_alt_m", origin_alt_m, "m");
    v("satellites", satellites, "");
  }
  void Check() const;
};

struct BatteryOptions {
  double capacity_mah = 5000;
  int cells = 4;
  double cell_full_v = 4.2;
  double cell_empty_v = 3.5;
  double internal_resistance_ohm = 0.02;
  double hover_current_a = 18.0;   ///< current at hover thrust
  double idle_current_a = 0.5;     ///< electronics
  template <class V>
  void Fields(V& v) {
    v("capacity_mah", capacity_mah, "mAh");
    v("cells", cells, "");
    v("cell_full_v", cell_full_v, "V");
    v("cell_empty_v", cell_empty_v, "V");
    v("internal_resistance_ohm", internal_resistance_ohm, "ohm");
    v("hover_current_a", hover_current_a, "A");
    v("idle_current_a", idle_current_a, "A");
  }
  void Check() const;
};

struct SensorOptions {
  ImuOptions imu;
  BaroOptions baro;
  RangeOptions range;
  GpsOptions gps;
  BatteryOptions battery;
  template <class V>
  void Fields(V& v) {
    v("imu", imu, "");
    v("baro", baro, "");
    v("range", range, "");
    v("gps", gps, "");
    v("battery", battery, "");
  }
  void Check() const {
    imu.Check();
    baro.Check();
    range.Check();
    gps.Check();
    battery.Check();
  }
};

struct ImuSample {
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();  ///< specific force, body
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();  ///< body
};

struct GpsFix {
  enum Type : int8_t { kDenied = -1, kNone = 0, k3d = 3 };
  Type fix = kNone;
  int satellites = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();   ///< converted to world ENU
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero(); ///< world ENU
  int64_t utime = 0;
  bool fresh = false;  ///< a new fix this step
};

/// ENU offset from a WGS84 origin to latitude/longitude/height (local tangent plane).
void EnuToGeodetic(double lat0_deg, double lon0_deg, double alt0_m, const Eigen::Vector3d& enu_m,
                   double* lat_deg, double* lon_deg, double* alt_m);
/// Inverse of EnuToGeodetic.
Eigen::Vector3d GeodeticToEnu(double lat0_deg, double lon0_deg, double alt0_m, double lat_deg,
                              double lon_deg, double alt_m);

/// All sensors of the vehicle, sampled from the true state every simulation step.
class SensorSuite {
 public:
  SensorSuite(const SensorOptions& options, uint64_t seed);

  /// Samples every sensor due at `utime` (elapsed_s since the start) from the true state.
  /// `thrust_ratio` is thrust / weight (battery current), `armed` whether motors run.
  void Sample(const QuadModel& model, int64_t utime, double elapsed_s, double dt_s,
              bool armed);

  const ImuSample& imu() const { return imu_; }
  double baro_altitude_m() const { return baro_m_; }
  bool baro_fresh() const { return baro_fresh_; }
  bool range_valid() const { return range_valid_; }
  double range_m() const { return range_m_; }
  bool range_fresh() const { return range_fresh_; }
  const GpsFix& gps() const { return gps_; }
  double battery_v() const { return battery_v_; }
  double battery_remaining() const { return battery_remaining_; }
  const SensorOptions& options() const { return options_; }
  /// True if GPS is jammed at elapsed_s (configured denial).
  bool GpsDeniedAt(double elapsed_s) const;

 private:
  double N() { return normal_(rng_); }
  bool Due(double rate_hz, double elapsed_s, double dt_s) const;

  SensorOptions options_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  Eigen::Vector3d accel_bias_, gyro_bias_;
  ImuSample imu_;
  double baro_offset_m_ = 0, baro_m_ = 0;
  bool baro_fresh_ = false;
  bool range_valid_ = false, range_fresh_ = false;
  double range_m_ = 0;
  Eigen::Vector3d gps_drift_ = Eigen::Vector3d::Zero();
  GpsFix gps_;
  double outage_until_s_ = -1;
  double battery_used_mah_ = 0, battery_v_ = 0, battery_remaining_ = 1;
};

}  // namespace evp::flight
