#include "circle_flight.h"

#include <cmath>

namespace evp::gui::test {
namespace {

// Unit quaternion (w, x, y, z) of a row-major rotation matrix.
void QuaternionFromMatrix(const double R[9], double q[4]) {
  const double tr = R[0] + R[4] + R[8];
  if (tr > 0) {
    const double s = 0.5 / std::sqrt(tr + 1.0);
    q[0] = 0.25 / s;
    q[1] = (R[7] - R[5]) * s;
    q[2] = (R[2] - R[6]) * s;
    q[3] = (R[3] - R[1]) * s;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    const double s = 2.0 * std::sqrt(1.0 + R[0] - R[4] - R[8]);
    q[0] = (R[7] - R[5]) / s;
    q[1] = 0.25 * s;
    q[2] = (R[1] + R[3]) / s;
    q[3] = (R[2] + R[6]) / s;
  } else if (R[4] > R[8]) {
    const double s = 2.0 * std::sqrt(1.0 + R[4] - R[0] - R[8]);
    q[0] = (R[2] - R[6]) / s;
    q[1] = (R[1] + R[3]) / s;
    q[2] = 0.25 * s;
    q[3] = (R[5] + R[7]) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + R[8] - R[0] - R[4]);
    q[0] = (R[3] - R[1]) / s;
    q[1] = (R[2] + R[6]) / s;
    q[2] = (R[5] + R[7]) / s;
    q[3] = 0.25 * s;
  }
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (int i = 0; i < 4; ++i) q[i] /= n;
}

}  // namespace

CircleFlight::CircleFlight(double radius_m, double altitude_m, double period_s, uint32_t seed)
    : radius_m_(radius_m), altitude_m_(altitude_m), period_s_(period_s), rng_(seed) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& p : points_) {
    // Ground texture points in a ring under the flight.
    const double a = M_PI * u(rng_), r = radius_m_ + 0.45 * radius_m_ * u(rng_);
    p[0] = static_cast<float>(radius_m_ + r * std::cos(a));
    p[1] = static_cast<float>(r * std::sin(a));
    p[2] = static_cast<float>(0.05 * u(rng_));
  }
}

void CircleFlight::CameraAt(double t_s, double p[3], double q[4]) const {
  const double w = 2 * M_PI / period_s_;
  const double a = w * t_s - M_PI;                // starts at the origin, centre (radius, 0)
  const double climb = std::min(1.0, t_s / 4.0);  // take-off over 4 s
  p[0] = radius_m_ + radius_m_ * std::cos(a);
  p[1] = radius_m_ * std::sin(a);
  p[2] = altitude_m_ * climb;
  const double yaw = a + M_PI / 2;  // heading along the tangent
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double world_from_body[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  // body_from_camera columns (0,-1,0), (-1,0,0), (0,0,-1).
  const double body_from_camera[9] = {0, -1, 0, -1, 0, 0, 0, 0, -1};
  double R[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      R[3 * i + j] = 0;
      for (int k = 0; k < 3; ++k)
        R[3 * i + j] += world_from_body[3 * i + k] * body_from_camera[3 * k + j];
    }
  }
  QuaternionFromMatrix(R, q);
}

void CircleFlight::EstimateOffset(double t_s, double out[3]) const {
  const double g = std::min(1.0, t_s / 30.0);  // drift grows
  out[0] = g * (0.6 * std::sin(0.21 * t_s) + 0.15 * std::sin(1.7 * t_s));
  out[1] = g * (0.5 * std::cos(0.17 * t_s) - 0.5 + 0.12 * std::sin(2.3 * t_s));
  out[2] = g * 0.25 * std::sin(0.33 * t_s);
}

evp::body_state_t CircleFlight::Truth(double t_s) {
  evp::body_state_t m{};
  m.header.seq = seq_++;
  m.header.utime = Utime(t_s);
  m.header.frame_id = "world";
  CameraAt(t_s, m.camera_position_m, m.camera_orientation_wxyz);
  for (int i = 0; i < 3; ++i) m.position_m[i] = m.camera_position_m[i];
  m.orientation_wxyz[0] = 1.0;
  return m;
}

evp::pose_t CircleFlight::Pose(double t_s, int8_t tracking_state) {
  evp::pose_t m{};
  m.header.seq = seq_++;
  m.header.utime = Utime(t_s);
  m.header.frame_id = "world";
  m.image_seq = m.header.seq;
  m.frame_convention = evp::pose_t::FRAME_WORLD_METRIC;
  CameraAt(t_s, m.position_m, m.orientation_wxyz);
  double d[3];
  EstimateOffset(t_s, d);
  for (int i = 0; i < 3; ++i) m.position_m[i] += d[i];
  m.position_sigma_m = 0.2f;
  m.orientation_sigma_rad = 0.01f;
  m.tracking_state = tracking_state;
  m.reset_counter = reset_counter;
  m.tracked_features = 240 + static_cast<int32_t>(60 * std::sin(0.4 * t_s));
  m.processing_ms = 18.5f;
  return m;
}

evp::slam_map_t CircleFlight::Map(double t_s) {
  evp::slam_map_t m{};
  m.header.seq = seq_++;
  m.header.utime = Utime(t_s);
  m.header.frame_id = "world";
  m.frame_convention = evp::pose_t::FRAME_WORLD_METRIC;
  m.reset_counter = reset_counter;
  for (double t = 0; t <= t_s; t += 2.0) {
    evp::keyframe_pose_t kf{};
    kf.id = static_cast<int64_t>(t / 2.0);
    kf.utime = Utime(t);
    CameraAt(t, kf.position_m, kf.orientation_wxyz);
    double d[3];
    EstimateOffset(t, d);
    for (int i = 0; i < 3; ++i) kf.position_m[i] += d[i];
    m.keyframes.push_back(kf);
  }
  m.num_keyframes = static_cast<int32_t>(m.keyframes.size());
  // The points seen so far: a growing share of the ring.
  const int n = std::min(600, 100 + static_cast<int>(500 * t_s / period_s_));
  for (int i = 0; i < n; ++i) m.points_m.push_back({points_[i][0], points_[i][1], points_[i][2]});
  m.num_points = n;
  m.total_map_points = 8 * n;
  return m;
}

evp::slam_status_t CircleFlight::Status(double t_s) {
  evp::slam_status_t m{};
  m.header.seq = seq_++;
  m.header.utime = Utime(t_s);
  m.header.frame_id = "";
  m.tracking_state = evp::pose_t::STATE_OK;
  m.reset_counter = reset_counter;
  m.num_keyframes = static_cast<int32_t>(t_s / 2.0) + 1;
  m.num_map_points = 8 * std::min(600, 100 + static_cast<int>(500 * t_s / period_s_));
  m.tracked_features = 240;
  m.track_ms = 14.2f;
  m.local_mapping_ms = 80.0f;
  m.images_received = static_cast<int64_t>(t_s * 20);
  return m;
}

evp::telemetry_t CircleFlight::Telemetry(double t_s) {
  evp::telemetry_t m{};
  m.header.seq = seq_++;
  m.header.utime = Utime(t_s);
  m.header.frame_id = "body";
  m.attitude_wxyz[0] = 1.0;
  m.accel_m_s2[2] = 9.81;
  double p[3], q[4];
  CameraAt(t_s, p, q);
  m.baro_altitude_m = p[2];
  m.range_valid = true;
  m.range_m = p[2];
  m.gps_fix = evp::telemetry_t::GPS_DENIED;
  m.battery_v = 15.6;
  m.battery_remaining = 0.8f;
  m.mission_state = evp::telemetry_t::MISSION_FLYING;
  m.position_source = evp::telemetry_t::SOURCE_VISION;
  m.estimation_enabled = true;
  m.pose_age_s = 0.06f;
  m.num_acks = 0;
  return m;
}

evp::node_status_t CircleFlight::NodeStatus(double t_s, const char* node, int64_t rejects) {
  evp::node_status_t m{};
  m.header.seq = seq_++;
  m.header.utime = Utime(t_s);
  m.header.frame_id = "";
  m.node = node;
  m.level = evp::node_status_t::LEVEL_OK;
  evp::counter_t c;
  c.name = "rx.IMAGE.ok";
  c.value = static_cast<int64_t>(t_s * 20);
  m.counters.push_back(c);
  c.name = "rx.IMAGE.rejected.bad_size";
  c.value = rejects;
  m.counters.push_back(c);
  m.num_counters = static_cast<int32_t>(m.counters.size());
  m.num_acks = 0;
  return m;
}

evp::image_t CircleFlight::Image(double t_s) {
  evp::image_t m{};
  m.header.seq = seq_++;
  m.header.utime = Utime(t_s);
  m.header.frame_id = "camera";
  m.width = 16;
  m.height = 8;
  m.row_stride = 16;
  m.pixel_format = evp::image_t::PIXEL_GRAY8;
  m.compression = evp::image_t::COMPRESSION_RAW;
  m.size = 16 * 8;
  m.data.assign(16 * 8, 100);
  return m;
}

}  // namespace evp::gui::test
