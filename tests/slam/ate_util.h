#pragma once
// Absolute trajectory error after Sim(3) or SE(3) alignment (Umeyama 1991), for the SLAM system
// tests.
// Deliberately independent of evp::slam::AlignUmeyama so that it checks the system, not itself.

#include <Eigen/Dense>

#include <cmath>
#include <vector>

namespace evp::test {

struct AteResult {
  double rmse_m = 0;   // RMS position error after alignment
  double scale = 1;    // estimated -> truth scale
  double max_m = 0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

// Aligns `estimate` onto `truth` (same length >= 3) with a similarity (with_scale) or a rigid
// transform and returns the error.
inline AteResult Ate(const std::vector<Eigen::Vector3d>& estimate,
                     const std::vector<Eigen::Vector3d>& truth, bool with_scale) {
  const int n = static_cast<int>(estimate.size());
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mt = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    me += estimate[i];
    mt += truth[i];
  }
  me /= n;
  mt /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_e = 0;
  for (int i = 0; i < n; ++i) {
    cov += (truth[i] - mt) * (estimate[i] - me).transpose();
    var_e += (estimate[i] - me).squaredNorm();
  }
  cov /= n;
  var_e /= n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) s(2, 2) = -1;
  AteResult r;
  r.rotation = svd.matrixU() * s * svd.matrixV().transpose();
  r.scale = with_scale && var_e > 0 ? (svd.singularValues().asDiagonal() * s).trace() / var_e : 1.0;
  r.translation = mt - r.scale * r.rotation * me;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double e = (r.scale * r.rotation * estimate[i] + r.translation - truth[i]).norm();
    sum += e * e;
    r.max_m = std::max(r.max_m, e);
  }
  r.rmse_m = std::sqrt(sum / n);
  return r;
}

inline AteResult AteSim3(const std::vector<Eigen::Vector3d>& estimate,
                         const std::vector<Eigen::Vector3d>& truth) {
  return Ate(estimate, truth, true);
}
inline AteResult AteSe3(const std::vector<Eigen::Vector3d>& estimate,
                        const std::vector<Eigen::Vector3d>& truth) {
  return Ate(estimate, truth, false);
}

// Length of a polyline.
inline double PathLength(const std::vector<Eigen::Vector3d>& p) {
  double l = 0;
  for (std::size_t i = 1; i < p.size(); ++i) l += (p[i] - p[i - 1]).norm();
  return l;
}

}  // namespace evp::test
