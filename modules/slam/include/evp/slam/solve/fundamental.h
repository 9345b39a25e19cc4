#pragma once
/// Fundamental matrix between two views: normalized 8-point algorithm and ORB-SLAM's symmetric
/// epipolar-distance score. Pixels are undistorted pixel coordinates.

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "evp/slam/solve/two_view_score.h"

namespace evp::slam {

/// The fundamental matrix F21 (px2^T F21 px1 = 0, homogeneous pixels) from >= 8
/// correspondences by the normalized 8-point algorithm, rank 2 enforced. Returns nullopt for
/// fewer than 8 points, non-finite input or a degenerate configuration. Any thread; pure.
std::optional<Eigen::Matrix3d> ComputeFundamental8Point(const std::vector<Eigen::Vector2d>& px1,
                                                        const std::vector<Eigen::Vector2d>& px2);

/// ORB-SLAM's symmetric score of `f21` over all matches: for each direction the squared
/// point-to-epipolar-line distance (px^2) times inv_sigma2[i] gives chi2; a match is an inlier
/// when both chi2 < `chi2_inlier` (3.841, one degree of freedom), and each inlying direction adds
/// `chi2_score - chi2` to the score (`chi2_score` = 5.991 so that the scores of H and F compare).
TwoViewScore ScoreFundamental(const Eigen::Matrix3d& f21, const std::vector<Eigen::Vector2d>& px1,
                              const std::vector<Eigen::Vector2d>& px2,
                              const std::vector<double>& inv_sigma2, double chi2_inlier,
                              double chi2_score);

}  // namespace evp::slam
