#pragma once
/// Least-squares similarity alignment of point sets (Umeyama, PAMI 1991).

#include <Eigen/Core>
#include <vector>

namespace evp::eval {

/// A similarity transform: p' = scale * rotation * p + translation.
struct Sim3 {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const {
    return scale * (rotation * p) + translation;
  }
};

/// The transform minimizing sum |target_i - T * source_i|^2: rigid (scale fixed to 1) or with
/// scale. Handles reflections (det = +1 always). Throws EvalError if there are fewer than 3
/// points, the sizes differ, or either set has no spread (all points identical).
Sim3 AlignUmeyama(const std::vector<Eigen::Vector3d>& source,
                  const std::vector<Eigen::Vector3d>& target, bool with_scale);

}  // namespace evp::eval
