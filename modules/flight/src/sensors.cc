#include "evp/flight/sensors.h"

#include <cmath>

#include "evp/common/options.h"

namespace evp::flight {

namespace {
constexpr double kWgs84A = 6378137.0;
constexpr double kWgs84E2 = 6.69437999014e-3;
constexpr double kDegToRad = M_PI / 180.0;
}  // namespace

void ImuOptions::Check() const {
  EVP_CONFIG_CHECK(accel_noise_m_s2 >= 0 && gyro_noise_rad_s >= 0, "imu noise must be >= 0");
  EVP_CONFIG_CHECK(accel_bias_walk_m_s2_sqrt_s >= 0 && gyro_bias_walk_rad_s_sqrt_s >= 0,
                   "imu bias walk must be >= 0");
  EVP_CONFIG_CHECK(accel_bias_initial_m_s2 >= 0 && gyro_bias_initial_rad_s >= 0,
                   "imu initial bias must be >= 0");
}
void BaroOptions::Check() const {
  EVP_CONFIG_CHECK(rate_hz > 0, "baro.rate_hz must be > 0");
  EVP_CONFIG_CHECK(noise_m >= 0 && drift_m_sqrt_s >= 0, "baro noise/drift must be >= 0");
}
void RangeOptions::Check() const {
  EVP_CONFIG_CHECK(rate_hz > 0, "range.rate_hz must be > 0");
  EVP_CONFIG_CHECK(noise_m >= 0, "range.noise_m must be >= 0");
  EVP_CONFIG_CHECK(min_m >= 0 && max_m > min_m, "range: need 0 <= min_m < max_m");
  EVP_CONFIG_CHECK(max_tilt_deg > 0 && max_tilt_deg < 90, "range.max_tilt_deg in (0, 90)");
}
void GpsOptions::Check() const {
  EVP_CONFIG_CHECK(rate_hz > 0 && rate_hz <= 100, "gps.rate_hz in (0, 100]");
  EVP_CONFIG_CHECK(noise_horizontal_m >= 0 && noise_vertical_m >= 0 && drift_sigma_m >= 0 &&
                       velocity_noise_m_s >= 0,
                   "gps noise must be >= 0");
  EVP_CONFIG_CHECK(drift_time_constant_s > 0, "gps.drift_time_constant_s must be > 0");
  EVP_CONFIG_CHECK(outage_rate_per_min >= 0 && outage_duration_s >= 0, "gps outages must be >= 0");
  EVP_CONFIG_CHECK(std::abs(origin_lat_deg) < 89 && std::abs(origin_lon_deg) <= 180,
                   "gps origin out of range");
  EVP_CONFIG_CHECK(satellites >= 4 && satellites < 100, "gps.satellites in [4, 100)");
}
void BatteryOptions::Check() const {
  EVP_CONFIG_CHECK(capacity_mah > 0 && cells > 0, "battery capacity and cells must be > 0");
  EVP_CONFIG_CHECK(cell_full_v > cell_empty_v && cell_empty_v > 0, "battery cell voltages");
  EVP_CONFIG_CHECK(internal_resistance_ohm >= 0 && hover_current_a >= 0 && idle_current_a >= 0,
                   "battery resistance and currents must be >= 0");
}

void EnuToGeodetic(double lat0_deg, double lon0_deg, double alt0_m, const Eigen::Vector3d& enu,
                   double* lat_deg, double* lon_deg, double* alt_m) {
  const double lat0 = lat0_deg * kDegToRad;
  const double s = std::sin(lat0);
  const double w = std::sqrt(1.0 - kWgs84E2 * s * s);
  const double rn = kWgs84A / w;                        // prime vertical radius
  const double rm = kWgs84A * (1.0 - kWgs84E2) / (w * w * w);  // meridian radius
  *lat_deg = lat0_deg + enu.y() / (rm + alt0_m) / kDegToRad;
  *lon_deg = lon0_deg + enu.x() / ((rn + alt0_m) * std::cos(lat0)) / kDegToRad;
  *alt_m = alt0_m + enu.z();
}

Eigen::Vector3d GeodeticToEnu(double lat0_deg, double lon0_deg, double alt0_m, double lat_deg,
                              double lon_deg, double alt_m) {
  const double lat0 = lat0_deg * kDegToRad;
  const double s = std::sin(lat0);
  const double w = std::sqrt(1.0 - kWgs84E2 * s * s);
  const double rn = kWgs84A / w;
  const double rm = kWgs84A * (1.0 - kWgs84E2) / (w * w * w);
  return Eigen::Vector3d((lon_deg - lon0_deg) * kDegToRad * (rn + alt0_m) * std::cos(lat0),
                         (lat_deg - lat0_deg) * kDegToRad * (rm + alt0_m), alt_m - alt0_m);
}

SensorSuite::SensorSuite(const SensorOptions& options, uint64_t seed)
    : options_(options), rng_(seed) {
  const ImuOptions& o = options_.imu;
  accel_bias_ = Eigen::Vector3d(N(), N(), N()) * o.accel_bias_initial_m_s2;
  gyro_bias_ = Eigen::Vector3d(N(), N(), N()) * o.gyro_bias_initial_rad_s;
  battery_v_ = options_.battery.cells * options_.battery.cell_full_v;
}

bool SensorSuite::Due(double rate_hz, double elapsed_s, double dt_s) const {
  // A sample whenever elapsed time crosses a multiple of the sensor period.
  return std::floor(elapsed_s * rate_hz + 1e-9) != std::floor((elapsed_s - dt_s) * rate_hz + 1e-9);
}

bool SensorSuite::GpsDeniedAt(double t) const {
  const GpsOptions& g = options_.gps;
  if (g.denied) return true;
  if (g.denied_from_s < 0 || t < g.denied_from_s) return false;
  return g.denied_until_s < 0 || t < g.denied_until_s;
}

void SensorSuite::Sample(const QuadModel& model, int64_t utime, double t, double dt, bool armed) {
  const QuadState& s = model.state();
  // IMU, every step.
  const ImuOptions& io = options_.imu;
  accel_bias_ += Eigen::Vector3d(N(), N(), N()) * io.accel_bias_walk_m_s2_sqrt_s * std::sqrt(dt);
  gyro_bias_ += Eigen::Vector3d(N(), N(), N()) * io.gyro_bias_walk_rad_s_sqrt_s * std::sqrt(dt);
  imu_.accel_m_s2 =
      model.SpecificForceBody() + accel_bias_ + Eigen::Vector3d(N(), N(), N()) * io.accel_noise_m_s2;
  imu_.gyro_rad_s =
      s.angular_rate_rad_s + gyro_bias_ + Eigen::Vector3d(N(), N(), N()) * io.gyro_noise_rad_s;

  // Barometer.
  baro_fresh_ = Due(options_.baro.rate_hz, t, dt);
  baro_offset_m_ += N() * options_.baro.drift_m_sqrt_s * std::sqrt(dt);
  if (baro_fresh_) baro_m_ = s.position_m.z() + baro_offset_m_ + N() * options_.baro.noise_m;

  // Downward range sensor along body -z to the plane z = 0.
  range_fresh_ = Due(options_.range.rate_hz, t, dt);
  if (range_fresh_) {
    const double cos_tilt = (s.world_from_body * Eigen::Vector3d::UnitZ()).z();
    const double noise = N() * options_.range.noise_m;
    range_valid_ = false;
    if (cos_tilt > std::cos(options_.range.max_tilt_deg * kDegToRad)) {
      const double r = s.position_m.z() / cos_tilt + noise;
      range_valid_ = r >= options_.range.min_m && r <= options_.range.max_m;
      range_m_ = range_valid_ ? r : 0.0;
    }
  }

  // GPS.
  const GpsOptions& go = options_.gps;
  const double a = std::exp(-dt / go.drift_time_constant_s);
  gps_drift_ = a * gps_drift_ + std::sqrt(1 - a * a) * go.drift_sigma_m *
                                    Eigen::Vector3d(N(), N(), 0.5 * N());
  if (go.outage_rate_per_min > 0 && t >= outage_until_s_ &&
      uniform_(rng_) < go.outage_rate_per_min / 60.0 * dt) {
    outage_until_s_ = t + go.outage_duration_s;
  }
  gps_.fresh = Due(go.rate_hz, t, dt);
  if (gps_.fresh) {
    gps_.utime = utime;
    if (GpsDeniedAt(t)) {
      gps_.fix = GpsFix::kDenied;
      gps_.satellites = 0;
    } else if (t < outage_until_s_) {
      gps_.fix = GpsFix::kNone;
      gps_.satellites = 2;
    } else {
      gps_.fix = GpsFix::k3d;
      gps_.satellites = go.satellites;
      gps_.position_m = s.position_m + gps_drift_ +
                        Eigen::Vector3d(N() * go.noise_horizontal_m, N() * go.noise_horizontal_m,
                                        N() * go.noise_vertical_m);
      gps_.velocity_m_s = s.velocity_m_s + Eigen::Vector3d(N(), N(), N()) * go.velocity_noise_m_s;
      EnuToGeodetic(go.origin_lat_deg, go.origin_lon_deg, go.origin_alt_m, gps_.position_m,
                    &gps_.lat_deg, &gps_.lon_deg, &gps_.alt_m);
    }
  }

  // Battery: current grows with thrust^1.5 (momentum theory), voltage sags with the load.
  const BatteryOptions& bo = options_.battery;
  const double weight = model.options().mass_kg * model.options().gravity_m_s2;
  const double ratio = model.Thrust() / weight;
  const double current =
      bo.idle_current_a + (armed ? bo.hover_current_a * std::pow(std::max(ratio, 0.0), 1.5) : 0.0);
  battery_used_mah_ += current * dt / 3.6;
  battery_remaining_ = std::max(0.0, 1.0 - battery_used_mah_ / bo.capacity_mah);
  battery_v_ = bo.cells * (bo.cell_empty_v + (bo.cell_full_v - bo.cell_empty_v) * battery_remaining_) -
               current * bo.internal_resistance_ohm;
}

}  // namespace evp::flight
