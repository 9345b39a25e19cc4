#pragma once
/// Similarity transforms and their closed-form estimation from point pairs (Umeyama / Horn), used
/// to align trajectories and, later, in loop closing.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <vector>

namespace evp::slam {

/// b_from_a as a similarity: x_in_b = scale * rotation * x_in_a + translation.
struct Sim3 {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const {
    return scale * (rotation * x) + translation;
  }
  /// Composition: (this * o)(x) = this(o(x)).
  Sim3 operator*(const Sim3& o) const {
    Sim3 c;
    c.scale = scale * o.scale;
    c.rotation = rotation * o.rotation;
    c.translation = scale * (rotation * o.translation) + translation;
    return c;
  }
  /// The inverse similarity (a_from_b).
  Sim3 Inverse() const {
    Sim3 s;
    s.scale = 1.0 / scale;
    s.rotation = rotation.transpose();
    s.translation = -(s.scale * (s.rotation * translation));
    return s;
  }
};

/// The similarity b_from_a minimizing sum |b_i - (s R a_i + t)|^2 (Umeyama 1991); scale fixed
/// to 1 unless `estimate_scale`. nullopt for fewer than 3 pairs, non-finite input or a
/// degenerate (collinear / coincident) configuration. Pure.
std::optional<Sim3> AlignUmeyama(const std::vector<Eigen::Vector3d>& points_in_a,
                                 const std::vector<Eigen::Vector3d>& points_in_b,
                                 bool estimate_scale);

}  // namespace evp::slam
