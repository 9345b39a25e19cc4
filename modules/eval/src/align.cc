#include "evp/eval/align.h"

#include <Eigen/SVD>
#include <string>

#include "evp/eval/trajectory.h"

namespace evp::eval {

namespace {

// Relative threshold below which a point set counts as one point (spread vs magnitude).
constexpr double kMinRelativeSpread = 1e-12;

double Spread(const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& mean, double* scale) {
  double var = 0.0, mag = 0.0;
  for (const auto& x : p) {
    var += (x - mean).squaredNorm();
    mag = std::max(mag, x.squaredNorm());
  }
  *scale = mag;
  return var / double(p.size());
}

}  // namespace

Sim3 AlignUmeyama(const std::vector<Eigen::Vector3d>& source,
                  const std::vector<Eigen::Vector3d>& target, bool with_scale) {
  if (source.size() != target.size()) throw EvalError("alignment: point counts differ");
  if (source.size() < 3) {
    throw EvalError("alignment needs at least 3 pose pairs, got " + std::to_string(source.size()));
  }
  const double n = double(source.size());
  Eigen::Vector3d mu_s = Eigen::Vector3d::Zero(), mu_t = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < source.size(); ++i) {
    mu_s += source[i];
    mu_t += target[i];
  }
  mu_s /= n;
  mu_t /= n;
  double mag_s, mag_t;
  const double var_s = Spread(source, mu_s, &mag_s);
  const double var_t = Spread(target, mu_t, &mag_t);
  if (!(var_s > kMinRelativeSpread * std::max(1.0, mag_s))) {
    throw EvalError("alignment: all estimated positions are identical (no motion)");
  }
  if (!(var_t > kMinRelativeSpread * std::max(1.0, mag_t))) {
    throw EvalError("alignment: all ground-truth positions are identical (no motion)");
  }
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < source.size(); ++i) {
    cov += (target[i] - mu_t) * (source[i] - mu_s).transpose();
  }
  cov /= n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2, 2) = -1.0;
  Sim3 out;
  out.rotation = svd.matrixU() * s * svd.matrixV().transpose();
  out.scale = with_scale ? (svd.singularValues().asDiagonal() * s).trace() / var_s : 1.0;
  out.translation = mu_t - out.scale * out.rotation * mu_s;
  return out;
}

}  // namespace evp::eval
