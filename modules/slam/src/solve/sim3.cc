#include "evp/slam/solve/sim3.h"

#include <Eigen/SVD>

#include <cmath>

namespace evp::slam {

std::optional<Sim3> AlignUmeyama(const std::vector<Eigen::Vector3d>& points_in_a,
                                 const std::vector<Eigen::Vector3d>& points_in_b,
                                 bool estimate_scale) {
  const size_t n = points_in_a.size();
  if (n < 3 || points_in_b.size() != n) return std::nullopt;
  Eigen::Vector3d mean_a = Eigen::Vector3d::Zero(), mean_b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    if (!points_in_a[i].allFinite() || !points_in_b[i].allFinite()) return std::nullopt;
    mean_a += points_in_a[i];
    mean_b += points_in_b[i];
  }
  mean_a /= static_cast<double>(n);
  mean_b /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_a = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d da = points_in_a[i] - mean_a;
    const Eigen::Vector3d db = points_in_b[i] - mean_b;
    cov += db * da.transpose();
    var_a += da.squaredNorm();
  }
  cov /= static_cast<double>(n);
  var_a /= static_cast<double>(n);
  if (!(var_a > 1e-18)) return std::nullopt;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  // Collinear points leave the rotation about their line undetermined.
  if (!(d(1) > 1e-12 * std::max(1.0, d(0)))) return std::nullopt;
  Eigen::Vector3d sign = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) sign(2) = -1.0;
  Sim3 out;
  out.rotation = svd.matrixU() * sign.asDiagonal() * svd.matrixV().transpose();
  out.scale = estimate_scale ? d.dot(sign) / var_a : 1.0;
  if (!(out.scale > 0)) return std::nullopt;
  out.translation = mean_b - out.scale * (out.rotation * mean_a);
  if (!out.rotation.allFinite() || !out.translation.allFinite()) return std::nullopt;
  return out;
}

}  // namespace evp::slam
