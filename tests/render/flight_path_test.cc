#include "evp/render/flight_path.h"

#include <gtest/gtest.h>

#include <cmath>

#include "evp/common/options.h"

namespace evp::render {
namespace {

FlightPathOptions Circle() {
  FlightPathOptions o;
  o.type = "circle";
  o.altitude_m = 1.8;
  o.speed_m_s = 0.5;
  o.accel_m_s2 = 0.4;
  o.hover_s = 1.0;
  o.circle.radius_m = 2.2;
  o.circle.centre_x_m = 1.0;
  o.circle.centre_y_m = -2.0;
  o.seed = 5;
  return o;
}

TEST(FlightPath, CircleKeepsRadiusAltitudeAndSpeed) {
  const FlightPathOptions o = Circle();
  const FlightPath f(o);
  EXPECT_NEAR(f.length_m(), 2 * M_PI * 2.2, 0.01);
  // Duration: two hovers + the path at cruise speed + the time lost to the two ramps (v / a).
  EXPECT_NEAR(f.duration_s(), 2.0 + f.length_m() / 0.5 + 0.5 / 0.4, 0.05);
  const double mid = 0.5 * f.duration_s();
  for (double t = 5.0; t < f.duration_s() - 5.0; t += 0.5) {
    const BodyState s = f.At(t);
    const Eigen::Vector3d p = s.world_from_body.translation();
    EXPECT_NEAR(std::hypot(p.x() - 1.0, p.y() + 2.0), 2.2, 0.01) << t;
    EXPECT_NEAR(p.z(), 1.8, 4 * o.wobble.altitude_m) << t;
    EXPECT_NEAR(std::hypot(s.velocity_m_s.x(), s.velocity_m_s.y()), 0.5, 0.02) << t;
    // Nose along the path (counter-clockwise: velocity heading = yaw), within the wobble.
    const double heading = std::atan2(s.velocity_m_s.y(), s.velocity_m_s.x());
    EXPECT_NEAR(std::remainder(s.yaw_rad - heading, 2 * M_PI), 0.0, 0.05) << t;
  }
  EXPECT_GT(f.At(mid).t_s, 0.0);
  // Hovering at the start above the first path point.
  const Eigen::Vector3d start = f.At(0.0).world_from_body.translation();
  EXPECT_NEAR(start.x(), 1.0 + 2.2, 1e-3);
  EXPECT_NEAR(start.y(), -2.0, 1e-3);
}

TEST(FlightPath, TiltFollowsAcceleration) {
  FlightPathOptions o;
  o.type = "line";
  o.line.heading_deg = 90.0;  // north
  o.line.length_m = 40.0;
  o.speed_m_s = 4.0;
  o.accel_m_s2 = 1.0;
  o.wobble.roll_pitch_deg = 0.0;
  o.wobble.yaw_deg = 0.0;
  o.wobble.altitude_m = 0.0;
  const FlightPath f(o);
  // Accelerating forward: nose down (positive pitch about the FLU y axis) by atan(a / g).
  const BodyState acc = f.At(o.hover_s + 2.0);
  EXPECT_NEAR(acc.pitch_rad, std::atan(1.0 / 9.81), 0.01);
  EXPECT_NEAR(acc.yaw_rad, M_PI / 2, 1e-6);
  // Cruising: level. Braking: nose up.
  EXPECT_NEAR(f.At(0.5 * f.duration_s()).pitch_rad, 0.0, 1e-3);
  EXPECT_NEAR(f.At(f.duration_s() - o.hover_s - 2.0).pitch_rad, -std::atan(1.0 / 9.81), 0.01);
  // The forward axis of the body points north.
  const Eigen::Vector3d forward = f.At(0.5 * f.duration_s()).world_from_body.linear().col(0);
  EXPECT_NEAR(forward.y(), 1.0, 1e-6);
}

TEST(FlightPath, LawnmowerRowsAndTurns) {
  FlightPathOptions o;
  o.type = "lawnmower";
  o.line.start_x_m = -10.0;
  o.line.start_y_m = -5.0;
  o.line.length_m = 20.0;
  o.lawnmower.rows = 3;
  o.lawnmower.spacing_m = 5.0;
  const FlightPath f(o);
  EXPECT_NEAR(f.length_m(), 3 * 20.0 + 2 * M_PI * 2.5, 0.02);
  const Eigen::Vector3d end = f.At(f.duration_s()).world_from_body.translation();
  EXPECT_NEAR(end.x(), 10.0, 1e-3);  // odd number of rows: ends at the far side
  EXPECT_NEAR(end.y(), 5.0, 1e-3);
  // Mid-row of the second (westbound) row: heading west.
  double t = 0.0;
  for (; t < f.duration_s(); t += 0.1) {
    const Eigen::Vector3d p = f.At(t).world_from_body.translation();
    if (std::abs(p.y()) < 0.01 && std::abs(p.x()) < 1.0) break;
  }
  ASSERT_LT(t, f.duration_s());
  EXPECT_NEAR(std::abs(std::remainder(f.At(t).yaw_rad, 2 * M_PI)), M_PI, 0.05);
}

TEST(FlightPath, DeterministicPerSeed) {
  FlightPathOptions o = Circle();
  const FlightPath a(o), b(o);
  o.seed = 6;
  const FlightPath c(o);
  EXPECT_EQ(a.At(7.3).roll_rad, b.At(7.3).roll_rad);
  EXPECT_NE(a.At(7.3).roll_rad, c.At(7.3).roll_rad);
}

TEST(FlightPath, BadOptionsAreConfigErrors) {
  auto bad = [](auto edit) {
    FlightPathOptions o;
    edit(o);
    EXPECT_THROW(FlightPath{o}, ConfigError);
  };
  bad([](FlightPathOptions& o) { o.type = "spiral"; });
  bad([](FlightPathOptions& o) { o.speed_m_s = 0; });
  bad([](FlightPathOptions& o) { o.altitude_m = -1; });
  bad([](FlightPathOptions& o) { o.circle.radius_m = 0; });
  bad([](FlightPathOptions& o) { o.lawnmower.rows = 0; });
  bad([](FlightPathOptions& o) { o.yaw_mode = "random"; });
  bad([](FlightPathOptions& o) { o.wobble.roll_pitch_deg = 45; });
}

}  // namespace
}  // namespace evp::render
