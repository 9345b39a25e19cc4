#pragma once
// Trajectory builders for the evaluation tests.

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "evp/eval/trajectory.h"

namespace evp::eval::testing {

// A smooth 3-D trajectory (a wobbly helix) with `n` poses at `rate_hz`.
inline Trajectory Helix(int n, double rate_hz, double t0 = 100.0) {
  Trajectory t;
  t.name = "helix";
  for (int i = 0; i < n; ++i) {
    const double s = i / rate_hz;
    StampedPose p;
    p.t_s = t0 + s;
    p.world_from_camera.translation() =
        Eigen::Vector3d(3.0 * std::cos(0.4 * s), 2.0 * std::sin(0.4 * s), 1.0 + 0.1 * s);
    p.world_from_camera.linear() = (Eigen::AngleAxisd(0.4 * s, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(0.1 * std::sin(s), Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
    t.poses.push_back(p);
  }
  return t;
}

// Applies p' = (scale, R, t) to every pose: positions as a similarity, orientations rotated.
inline Trajectory Transform(const Trajectory& in, double scale, const Eigen::Matrix3d& r,
                            const Eigen::Vector3d& t) {
  Trajectory out = in;
  for (auto& p : out.poses) {
    p.world_from_camera.translation() = scale * r * p.world_from_camera.translation() + t;
    p.world_from_camera.linear() = r * p.world_from_camera.linear();
  }
  return out;
}

inline Eigen::Matrix3d SomeRotation() {
  return (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace evp::eval::testing
