#include "evp/slam/solve/fundamental.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <limits>

#include "normalize_points.h"

namespace evp::slam {

std::optional<Eigen::Matrix3d> ComputeFundamental8Point(const std::vector<Eigen::Vector2d>& px1,
                                                        const std::vector<Eigen::Vector2d>& px2) {
  const int n = static_cast<int>(px1.size());
  if (n < 8 || px2.size() != px1.size()) return std::nullopt;
  const auto n1 = internal::NormalizePoints(px1);
  const auto n2 = internal::NormalizePoints(px2);
  if (!n1 || !n2) return std::nullopt;

  Eigen::MatrixXd a(n, 9);
  for (int i = 0; i < n; ++i) {
    const double u1 = n1->points[i].x(), v1 = n1->points[i].y();
    const double u2 = n2->points[i].x(), v2 = n2->points[i].y();
    a.row(i) << u2 * u1, u2 * v1, u2, v2 * u1, v2 * v1, v2, u1, v1, 1;
  }
  const Eigen::Matrix<double, 9, 9> ata = a.transpose() * a;
  Eigen::JacobiSVD<Eigen::Matrix<double, 9, 9>> svd(ata, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  if (!(s(0) > 0) || s(7) < 1e-12 * s(0)) return std::nullopt;
  const Eigen::Matrix<double, 9, 1> f = svd.matrixV().col(8);
  Eigen::Matrix3d fn;
  fn << f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8);
  // Enforce rank 2.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd2(fn, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d = svd2.singularValues();
  d(2) = 0.0;
  fn = svd2.matrixU() * d.asDiagonal() * svd2.matrixV().transpose();
  Eigen::Matrix3d f21 = n2->transform.transpose() * fn * n1->transform;
  const double norm = f21.norm();
  if (!(norm > 0) || !f21.allFinite()) return std::nullopt;
  return f21 / norm;
}

TwoViewScore ScoreFundamental(const Eigen::Matrix3d& f21, const std::vector<Eigen::Vector2d>& px1,
                              const std::vector<Eigen::Vector2d>& px2,
                              const std::vector<double>& inv_sigma2, double chi2_inlier,
                              double chi2_score) {
  TwoViewScore out;
  const int n = static_cast<int>(px1.size());
  out.inliers.assign(n, false);
  for (int i = 0; i < n; ++i) {
    const double w = inv_sigma2[i];
    const Eigen::Vector3d x1 = px1[i].homogeneous();
    const Eigen::Vector3d x2 = px2[i].homogeneous();
    bool in = true;
    // Distance of px2 to the epipolar line of px1 in image 2.
    const Eigen::Vector3d l2 = f21 * x1;
    const double den2 = l2.x() * l2.x() + l2.y() * l2.y();
    const double num2 = l2.dot(x2);
    const double chi_a =
        den2 > 0 ? num2 * num2 / den2 * w : std::numeric_limits<double>::infinity();
    if (!(chi_a <= chi2_inlier)) {
      in = false;
    } else {
      out.score += chi2_score - chi_a;
    }
    // Distance of px1 to the epipolar line of px2 in image 1.
    const Eigen::Vector3d l1 = f21.transpose() * x2;
    const double den1 = l1.x() * l1.x() + l1.y() * l1.y();
    const double num1 = l1.dot(x1);
    const double chi_b =
        den1 > 0 ? num1 * num1 / den1 * w : std::numeric_limits<double>::infinity();
    if (!(chi_b <= chi2_inlier)) {
      in = false;
    } else {
      out.score += chi2_score - chi_b;
    }
    out.inliers[i] = in;
    if (in) ++out.num_inliers;
  }
  return out;
}

}  // namespace evp::slam
