#pragma once
/// Plane-induced homography between two views: normalized DLT and ORB-SLAM's symmetric transfer
/// score. Pixels are undistorted pixel coordinates.

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "evp/slam/solve/two_view_score.h"

namespace evp::slam {

/// The homography `cam2_from_cam1` in pixels (px2 ~ H21 * px1) from >= 4 correspondences, by the
/// normalized DLT (Hartley normalization, SVD). Returns nullopt for fewer than 4 points,
/// non-finite input, or a degenerate configuration (all points coincident, collinear). Any
/// thread; pure.
std::optional<Eigen::Matrix3d> ComputeHomographyDlt(const std::vector<Eigen::Vector2d>& px1,
                                                    const std::vector<Eigen::Vector2d>& px2);

/// ORB-SLAM's symmetric transfer score of `h21` (px2 ~ h21 * px1) over all matches:
/// for each direction, chi2 = |transfer error|^2 * inv_sigma2[i]; a match is an inlier when both
/// chi2 < `chi2_threshold` (5.991 in ORB-SLAM), and each inlying direction adds
/// `chi2_threshold - chi2` to the score. `inv_sigma2` has one entry per match (1 / sigma_px^2).
TwoViewScore ScoreHomography(const Eigen::Matrix3d& h21, const std::vector<Eigen::Vector2d>& px1,
                             const std::vector<Eigen::Vector2d>& px2,
                             const std::vector<double>& inv_sigma2, double chi2_threshold);

}  // namespace evp::slam
