#include "evp/flight/msg_convert.h"

#include <Eigen/Geometry>

namespace evp::flight {

static_assert(static_cast<int>(MissionState::kFailsafe) == evp::telemetry_t::MISSION_FAILSAFE);
static_assert(static_cast<int>(MissionState::kLanded) == evp::telemetry_t::MISSION_LANDED);
static_assert(static_cast<int>(MissionState::kIdle) == evp::telemetry_t::MISSION_IDLE);
static_assert(static_cast<int>(PositionSource::kVision) == evp::telemetry_t::SOURCE_VISION);
static_assert(static_cast<int>(PositionSource::kNone) == evp::telemetry_t::SOURCE_NONE);
static_assert(kCmdLand == evp::mission_cmd_t::TYPE_LAND);
static_assert(kCmdConfigure == evp::mission_cmd_t::TYPE_CONFIGURE);
static_assert(kCmdResetSlam == evp::mission_cmd_t::TYPE_RESET_SLAM);
static_assert(kCmdSaveMap == evp::mission_cmd_t::TYPE_SAVE_MAP);
static_assert(kCmdLoadMap == evp::mission_cmd_t::TYPE_LOAD_MAP);
static_assert(GpsFix::kDenied == evp::telemetry_t::GPS_DENIED);
static_assert(GpsFix::k3d == evp::telemetry_t::GPS_3D);

std::string PatternName(int8_t pattern) {
  switch (pattern) {
    case evp::mission_config_t::PATTERN_LAWNMOWER: return "lawnmower";
    case evp::mission_config_t::PATTERN_CIRCLE: return "circle";
    case evp::mission_config_t::PATTERN_WAYPOINTS: return "waypoints";
    default: return "pattern " + std::to_string(pattern);
  }
}

int8_t PatternCode(const std::string& name) {
  if (name == "lawnmower") return evp::mission_config_t::PATTERN_LAWNMOWER;
  if (name == "circle") return evp::mission_config_t::PATTERN_CIRCLE;
  if (name == "waypoints") return evp::mission_config_t::PATTERN_WAYPOINTS;
  return -1;
}

MissionSpec FromMessage(const evp::mission_config_t& m) {
  MissionSpec s;
  s.pattern = PatternName(m.pattern);
  s.altitude_m = m.altitude_m;
  s.speed_m_s = m.speed_m_s;
  s.field_length_m = m.field_length_m;
  s.field_width_m = m.field_width_m;
  s.row_spacing_m = m.row_spacing_m;
  s.circle_radius_m = m.circle_radius_m;
  s.circle_laps = m.circle_laps;
  s.estimate_timeout_s = m.estimate_timeout_s;
  s.data_folder = m.data_folder;
  for (const evp::waypoint_t& w : m.waypoints) {
    WaypointSpec ws;
    ws.position_m = {w.position_m[0], w.position_m[1], w.position_m[2]};
    ws.speed_m_s = w.speed_m_s;
    ws.hold_s = w.hold_s;
    s.waypoints.push_back(ws);
  }
  return s;
}

evp::mission_config_t ToMessage(const MissionSpec& s) {
  evp::mission_config_t m{};
  m.pattern = PatternCode(s.pattern);
  m.altitude_m = s.altitude_m;
  m.speed_m_s = s.speed_m_s;
  m.field_length_m = s.field_length_m;
  m.field_width_m = s.field_width_m;
  m.row_spacing_m = s.row_spacing_m;
  m.circle_radius_m = s.circle_radius_m;
  m.circle_laps = s.circle_laps;
  m.estimate_timeout_s = s.estimate_timeout_s;
  m.data_folder = s.data_folder;
  for (const WaypointSpec& ws : s.waypoints) {
    evp::waypoint_t w{};
    for (int i = 0; i < 3 && i < static_cast<int>(ws.position_m.size()); ++i) {
      w.position_m[i] = ws.position_m[i];
    }
    w.speed_m_s = ws.speed_m_s;
    w.hold_s = ws.hold_s;
    m.waypoints.push_back(w);
  }
  m.num_waypoints = static_cast<int32_t>(m.waypoints.size());
  return m;
}

MissionCommand FromMessage(const evp::mission_cmd_t& msg) {
  MissionCommand c;
  c.id = msg.command_id;
  c.type = msg.type;
  c.has_mission = msg.has_mission;
  if (msg.has_mission) c.mission = FromMessage(msg.mission);
  c.has_link = msg.has_link;
  c.link.max_image_rate_hz = msg.link.max_image_rate_hz;
  c.link.pose_timeout_s = msg.link.pose_timeout_s;
  c.link.telemetry_rate_hz = msg.link.telemetry_rate_hz;
  return c;
}

VisionPose FromMessage(const evp::pose_t& msg) {
  VisionPose p;
  p.utime = msg.header.utime;
  p.metric = msg.frame_convention == evp::pose_t::FRAME_WORLD_METRIC;
  p.tracking_state = msg.tracking_state;
  p.reset_counter = msg.reset_counter;
  p.camera_position_m = Eigen::Vector3d(msg.position_m[0], msg.position_m[1], msg.position_m[2]);
  p.world_from_camera = Eigen::Quaterniond(msg.orientation_wxyz[0], msg.orientation_wxyz[1],
                                           msg.orientation_wxyz[2], msg.orientation_wxyz[3]);
  p.position_sigma_m = msg.position_sigma_m;
  return p;
}

namespace {
void Put(const Eigen::Vector3d& v, double out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = v(i);
}
void Put(const Eigen::Quaterniond& q, double out[4]) {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}
}  // namespace

evp::telemetry_t MakeTelemetry(const FlightSim& sim, int64_t seq, const LinkStats& link,
                               const std::deque<evp::cmd_ack_t>& acks) {
  evp::telemetry_t t{};
  t.header.seq = seq;
  t.header.utime = sim.utime();
  t.header.frame_id = "body";
  const SensorSuite& s = sim.sensors();
  Put(s.imu().accel_m_s2, t.accel_m_s2);
  Put(s.imu().gyro_rad_s, t.gyro_rad_s);
  Put(sim.nav().world_from_body.normalized(), t.attitude_wxyz);
  t.baro_altitude_m = s.baro_altitude_m();
  t.range_valid = s.range_valid();
  t.range_m = s.range_m();
  const GpsFix& g = s.gps();
  t.gps_fix = static_cast<int8_t>(g.fix);
  t.gps_satellites = static_cast<int8_t>(g.satellites);
  t.gps_lat_deg = g.lat_deg;
  t.gps_lon_deg = g.lon_deg;
  t.gps_alt_m = g.alt_m;
  Put(g.position_m, t.gps_position_m);
  t.battery_v = s.battery_v();
  t.battery_remaining = static_cast<float>(s.battery_remaining());
  t.mission_state = static_cast<int8_t>(sim.state());
  t.position_source = static_cast<int8_t>(sim.source());
  t.estimation_enabled = sim.estimation_enabled();
  t.pose_age_s = static_cast<float>(sim.pose_age_s());
  t.images_sent = link.images_sent;
  t.poses_received = link.poses_received;
  t.poses_rejected = link.poses_rejected;
  t.acks.assign(acks.begin(), acks.end());
  t.num_acks = static_cast<int32_t>(t.acks.size());
  return t;
}

evp::body_state_t MakeGroundTruth(const FlightSim& sim, int64_t seq) {
  evp::body_state_t b{};
  b.header.seq = seq;
  b.header.utime = sim.utime();
  b.header.frame_id = "world";
  const QuadState& s = sim.truth();
  Put(s.position_m, b.position_m);
  Put(s.world_from_body.normalized(), b.orientation_wxyz);
  Put(s.velocity_m_s, b.velocity_m_s);
  Put(s.angular_rate_rad_s, b.angular_rate_rad_s);
  const Eigen::Isometry3d wc = sim.TrueWorldFromCamera();
  Put(Eigen::Vector3d(wc.translation()), b.camera_position_m);
  Put(Eigen::Quaterniond(wc.linear()).normalized(), b.camera_orientation_wxyz);
  return b;
}

}  // namespace evp::flight
