// Model and sensor tests: hover equilibrium, accelerometer at rest, range geometry, GPS
// conversion and denial, wind statistics, determinism for a seed.
#include <gtest/gtest.h>

#include <cmath>

#include "evp/flight/flight_sim.h"
#include "evp/flight/quad_model.h"
#include "evp/flight/sensors.h"
#include "evp/flight/wind.h"
#include "flight_test_util.h"

namespace evp::flight {
namespace {

using ftest::CalmTruthOptions;
using ftest::Cmd;
using ftest::Configure;
using ftest::RunFor;

TEST(QuadModel, HoverRotorSpeedBalancesWeight) {
  QuadOptions o;
  QuadModel m(o);
  const double w = std::sqrt(o.mass_kg * o.gravity_m_s2 / (4 * o.thrust_coeff_n_s2));
  m.mutable_state().position_m = Eigen::Vector3d(0, 0, 5);
  m.mutable_state().on_ground = false;
  m.mutable_state().rotor_speed_rad_s.setConstant(w);
  for (int i = 0; i < 400; ++i) m.Step(Eigen::Vector4d::Constant(w), Eigen::Vector3d::Zero(), 0.0025);
  EXPECT_NEAR(m.state().position_m.z(), 5.0, 1e-6);
  EXPECT_LT(m.state().angular_rate_rad_s.norm(), 1e-9);
  // Rotor 0 faster than the others: it is front-left, so the vehicle rolls right (negative x
  // rate) and pitches up... i.e. torque x = y * T > 0, torque y = -x * T < 0.
  Eigen::Vector4d cmd = Eigen::Vector4d::Constant(w);
  cmd(0) += 20;
  for (int i = 0; i < 40; ++i) m.Step(cmd, Eigen::Vector3d::Zero(), 0.0025);
  EXPECT_GT(m.state().angular_rate_rad_s.x(), 0.0);
  EXPECT_LT(m.state().angular_rate_rad_s.y(), 0.0);
}

TEST(QuadModel, MotorLagIsFirstOrder) {
  QuadOptions o;
  QuadModel m(o);
  const double dt = 0.0025;
  const int n = static_cast<int>(o.motor_time_constant_s / dt + 0.5);
  for (int i = 0; i < n; ++i) m.Step(Eigen::Vector4d::Constant(500), Eigen::Vector3d::Zero(), dt);
  // After one time constant: 1 - 1/e of the step.
  EXPECT_NEAR(m.state().rotor_speed_rad_s(0), 500 * (1 - std::exp(-1.0)), 2.0);
}

TEST(QuadModel, WindPushesTheVehicleDownwind) {
  QuadOptions o;
  QuadModel m(o);
  const double w = std::sqrt(o.mass_kg * o.gravity_m_s2 / (4 * o.thrust_coeff_n_s2));
  m.mutable_state().position_m = Eigen::Vector3d(0, 0, 5);
  m.mutable_state().on_ground = false;
  m.mutable_state().rotor_speed_rad_s.setConstant(w);
  for (int i = 0; i < 400; ++i) m.Step(Eigen::Vector4d::Constant(w), Eigen::Vector3d(3, 0, 0), 0.0025);
  EXPECT_GT(m.state().velocity_m_s.x(), 0.3);
  EXPECT_LT(m.state().velocity_m_s.x(), 3.0);
}

TEST(Sensors, AccelerometerAtRestReadsGravityUp) {
  SensorOptions so;
  so.imu.accel_bias_initial_m_s2 = 0;
  so.imu.accel_bias_walk_m_s2_sqrt_s = 0;
  SensorSuite s(so, 7);
  QuadModel m(QuadOptions{});
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    s.Sample(m, i * 2500, i * 0.0025, 0.0025, false);
    mean += s.imu().accel_m_s2 / n;
  }
  EXPECT_NEAR(mean.z(), 9.81, 0.01);
  EXPECT_NEAR(mean.x(), 0.0, 0.01);
}

TEST(Sensors, RangeIsHeightOverCosineOfTilt) {
  SensorOptions so;
  so.range.noise_m = 0;
  SensorSuite s(so, 1);
  QuadModel m(QuadOptions{});
  m.mutable_state().position_m = Eigen::Vector3d(0, 0, 4.0);
  m.mutable_state().world_from_body = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX());
  for (int i = 1; i <= 10; ++i) s.Sample(m, i * 2500, i * 0.0025, 0.0025, false);
  ASSERT_TRUE(s.range_valid());
  EXPECT_NEAR(s.range_m(), 4.0 / std::cos(0.3), 1e-9);
  m.mutable_state().world_from_body = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX());
  for (int i = 11; i <= 20; ++i) s.Sample(m, i * 2500, i * 0.0025, 0.0025, false);
  EXPECT_FALSE(s.range_valid());  // beyond max_tilt_deg
}

TEST(Sensors, GeodeticConversionRoundTripsAndScales) {
  double lat, lon, alt;
  EnuToGeodetic(52.0, 5.0, 10.0, Eigen::Vector3d(100, 200, 3), &lat, &lon, &alt);
  // One degree of latitude is about 111.2 km at 52 deg.
  EXPECT_NEAR((lat - 52.0) * 111250.0, 200.0, 1.0);
  EXPECT_NEAR(alt, 13.0, 1e-9);
  const Eigen::Vector3d back = GeodeticToEnu(52.0, 5.0, 10.0, lat, lon, alt);
  EXPECT_NEAR((back - Eigen::Vector3d(100, 200, 3)).norm(), 0.0, 1e-6);
}

TEST(Sensors, GpsDenialWindowAndNoise) {
  SensorOptions so;
  so.gps.denied_from_s = 1.0;
  so.gps.denied_until_s = 2.0;
  SensorSuite s(so, 3);
  QuadModel m(QuadOptions{});
  int denied = 0, fixes = 0;
  double err2 = 0;
  for (int i = 1; i <= 1200; ++i) {
    const double t = i * 0.0025;
    s.Sample(m, i * 2500, t, 0.0025, false);
    if (!s.gps().fresh) continue;
    if (s.gps().fix == GpsFix::kDenied) {
      ++denied;
      EXPECT_GE(t, 1.0 - 1e-9);
      EXPECT_LT(t, 2.0 + 1e-9);
    } else {
      ++fixes;
      err2 += s.gps().position_m.head<2>().squaredNorm();
    }
  }
  EXPECT_EQ(denied, 10);
  EXPECT_EQ(fixes, 20);
  EXPECT_GT(std::sqrt(err2 / fixes), 0.05);  // noisy
  EXPECT_LT(std::sqrt(err2 / fixes), 1.5);
}

TEST(Wind, GustsHaveTheConfiguredSpread) {
  WindOptions o;
  o.mean_m_s = {2, 0, 0};
  o.gust_sigma_m_s = 1.0;
  o.gust_time_constant_s = 0.5;
  WindModel w(o, 11);
  double sum = 0, sum2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = w.Step(0.0025).x();
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 2.0, 0.1);
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), 1.0, 0.1);
}

MissionSpec SmallLawnmower() {
  MissionSpec m;
  m.pattern = "lawnmower";
  m.altitude_m = 6;
  m.field_length_m = 12;
  m.field_width_m = 6;
  m.row_spacing_m = 3;
  m.speed_m_s = 2;
  return m;
}

QuadState FlyWithSeed(int64_t seed) {
  FlightOptions o;  // estimated feedback on noisy GPS, gusty wind: every random process in use
  o.seed = seed;
  o.wind.mean_m_s = {1, 0.5, 0};
  o.wind.gust_sigma_m_s = 0.5;
  FlightSim sim(o);
  RunFor(&sim, 0.5);
  EXPECT_TRUE(sim.HandleCommand(Configure(1, SmallLawnmower()))->accepted);
  EXPECT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  RunFor(&sim, 20);
  return sim.truth();
}

TEST(FlightSim, DeterministicForASeed) {
  const QuadState a = FlyWithSeed(5), b = FlyWithSeed(5), c = FlyWithSeed(6);
  EXPECT_EQ(a.position_m, b.position_m);
  EXPECT_EQ(a.velocity_m_s, b.velocity_m_s);
  EXPECT_EQ(a.world_from_body.coeffs(), b.world_from_body.coeffs());
  EXPECT_GT((a.position_m - c.position_m).norm(), 1e-4);
  EXPECT_GT(a.position_m.z(), 3.0);  // really flying
}

TEST(FlightSim, CameraPoseFollowsTheMount) {
  FlightSim sim(CalmTruthOptions(1));
  const Eigen::Isometry3d wc = sim.TrueWorldFromCamera();
  // Level, heading east: the optical axis points down, image top (-y camera) points forward.
  EXPECT_NEAR((wc.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, 0, -1)).norm(), 0, 1e-12);
  EXPECT_NEAR((wc.linear() * -Eigen::Vector3d::UnitY() - Eigen::Vector3d(1, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((wc.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d(0, -1, 0)).norm(), 0, 1e-12);
}

}  // namespace
}  // namespace evp::flight
