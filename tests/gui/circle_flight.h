#pragma once
/// A synthetic circle flight for the viewer's tests: ground truth, a drifting estimate, a map
/// and the drone's telemetry at any time, as the EVP messages the viewer receives.

#include <cstdint>
#include <random>

#include "evp/body_state_t.hpp"
#include "evp/image_t.hpp"
#include "evp/node_status_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/slam_map_t.hpp"
#include "evp/slam_status_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::gui::test {

/// Circle of `radius_m` at `altitude_m` around (radius, 0) so that it starts at the origin,
/// one lap every `period_s`; the camera looks down, image top along the flight direction.
class CircleFlight {
 public:
  CircleFlight(double radius_m = 10.0, double altitude_m = 12.0, double period_s = 40.0,
               uint32_t seed = 7);

  /// Messages at flight time `t_s` (seconds since take-off), header utime = t0_utime + t_s.
  evp::body_state_t Truth(double t_s);
  evp::pose_t Pose(double t_s, int8_t tracking_state = evp::pose_t::STATE_OK);
  evp::slam_map_t Map(double t_s);
  evp::slam_status_t Status(double t_s);
  evp::telemetry_t Telemetry(double t_s);
  evp::node_status_t NodeStatus(double t_s, const char* node, int64_t rejects);
  evp::image_t Image(double t_s);

  /// Estimation error added to the truth at `t_s` (world frame, metres).
  void EstimateOffset(double t_s, double out[3]) const;

  int64_t t0_utime = 1700000000000000;
  int32_t reset_counter = 0;

 private:
  void CameraAt(double t_s, double p[3], double q_wxyz[4]) const;
  int64_t Utime(double t_s) const { return t0_utime + static_cast<int64_t>(t_s * 1e6); }

  double radius_m_, altitude_m_, period_s_;
  std::mt19937 rng_;
  int64_t seq_ = 0;
  float points_[600][3];
};

}  // namespace evp::gui::test
