#include "evp/slam/solve/homography.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <limits>

#include "normalize_points.h"

namespace evp::slam {

std::optional<Eigen::Matrix3d> ComputeHomographyDlt(const std::vector<Eigen::Vector2d>& px1,
                                                    const std::vector<Eigen::Vector2d>& px2) {
  const int n = static_cast<int>(px1.size());
  if (n < 4 || px2.size() != px1.size()) return std::nullopt;
  const auto n1 = internal::NormalizePoints(px1);
  const auto n2 = internal::NormalizePoints(px2);
  if (!n1 || !n2) return std::nullopt;

  Eigen::MatrixXd a(2 * n, 9);
  for (int i = 0; i < n; ++i) {
    const double u1 = n1->points[i].x(), v1 = n1->points[i].y();
    const double u2 = n2->points[i].x(), v2 = n2->points[i].y();
    a.row(2 * i) << 0, 0, 0, -u1, -v1, -1, v2 * u1, v2 * v1, v2;
    a.row(2 * i + 1) << u1, v1, 1, 0, 0, 0, -u2 * u1, -u2 * v1, -u2;
  }
  // A^T A has the same right singular vectors and is a fixed 9x9: faster than SVD of 2n x 9 and
  // well conditioned after normalization.
  const Eigen::Matrix<double, 9, 9> ata = a.transpose() * a;
  Eigen::JacobiSVD<Eigen::Matrix<double, 9, 9>> svd(ata, Eigen::ComputeFullV);
  const auto& s = svd.singularValues();
  // A one-dimensional null space is required; a second (near-)zero singular value means a
  // degenerate configuration (e.g. three of four points collinear).
  if (!(s(0) > 0) || s(7) < 1e-12 * s(0)) return std::nullopt;
  const Eigen::Matrix<double, 9, 1> h = svd.matrixV().col(8);
  Eigen::Matrix3d hn;
  hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d h21 = n2->transform.inverse() * hn * n1->transform;
  const double norm = h21.norm();
  if (!(norm > 0) || !h21.allFinite()) return std::nullopt;
  h21 /= norm;
  if (std::abs(h21.determinant()) < 1e-12) return std::nullopt;
  return h21;
}

TwoViewScore ScoreHomography(const Eigen::Matrix3d& h21, const std::vector<Eigen::Vector2d>& px1,
                             const std::vector<Eigen::Vector2d>& px2,
                             const std::vector<double>& inv_sigma2, double chi2_threshold) {
  TwoViewScore out;
  const int n = static_cast<int>(px1.size());
  out.inliers.assign(n, false);
  const Eigen::Matrix3d h12 = h21.inverse();
  if (!h12.allFinite()) return out;
  for (int i = 0; i < n; ++i) {
    const double w = inv_sigma2[i];
    bool in = true;
    // Transfer of px2 into image 1.
    const Eigen::Vector3d x1 = h12 * px2[i].homogeneous();
    const double chi1 = std::abs(x1.z()) > 1e-12
                            ? (px1[i] - x1.hnormalized()).squaredNorm() * w
                            : std::numeric_limits<double>::infinity();
    if (!(chi1 <= chi2_threshold)) {
      in = false;
    } else {
      out.score += chi2_threshold - chi1;
    }
    // Transfer of px1 into image 2.
    const Eigen::Vector3d x2 = h21 * px1[i].homogeneous();
    const double chi2 = std::abs(x2.z()) > 1e-12
                            ? (px2[i] - x2.hnormalized()).squaredNorm() * w
                            : std::numeric_limits<double>::infinity();
    if (!(chi2 <= chi2_threshold)) {
      in = false;
    } else {
      out.score += chi2_threshold - chi2;
    }
    out.inliers[i] = in;
    if (in) ++out.num_inliers;
  }
  return out;
}

}  // namespace evp::slam
