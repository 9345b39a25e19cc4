#pragma once
/// RANSAC PnP (relocalization): camera pose from 2D-3D matches with outliers.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/camera/pinhole_intrinsics.h"

namespace evp::slam {

/// Options of SolvePnpRansac.
struct PnpOptions {
  int max_iterations = 300;       ///< RANSAC iterations at most, count
  double confidence = 0.99;       ///< stop early when this probability of success is reached
  double inlier_chi2 = 5.991;     ///< inlier when |reproj err|^2 / sigma^2 < this, chi2
  int min_inliers = 15;           ///< fewer inliers = failure, count
  bool refine = true;             ///< refine on the inliers (Gauss-Newton) and re-classify

  template <class V>
  void Fields(V& v) {
    v("max_iterations", max_iterations, "count");
    v("confidence", confidence, "probability");
    v("inlier_chi2", inlier_chi2, "chi2");
    v("min_inliers", min_inliers, "count");
    v("refine", refine, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(max_iterations > 0, "pnp max_iterations must be > 0");
    EVP_CONFIG_CHECK(confidence > 0 && confidence < 1, "pnp confidence must be in (0, 1)");
    EVP_CONFIG_CHECK(inlier_chi2 > 0, "pnp inlier_chi2 must be > 0");
    EVP_CONFIG_CHECK(min_inliers >= 4, "pnp min_inliers must be >= 4");
  }
};

/// The pose found by SolvePnpRansac.
struct PnpResult {
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  std::vector<bool> inliers;  ///< one flag per correspondence
  int num_inliers = 0;
};

/// Camera pose from `points_in_world[i] <-> px[i]` (undistorted pixels), with minimal P3P
/// hypotheses (OpenCV's solveP3P) in a RANSAC seeded by `seed`, EPnP on the inliers, then
/// Gauss-Newton refinement. `sigma_px[i]` per match (empty = 1 px). nullopt if fewer than
/// min_inliers inliers, fewer than 4 points, or non-finite input. Any thread.
std::optional<PnpResult> SolvePnpRansac(const PnpOptions& options,
                                        const PinholeIntrinsics& intrinsics,
                                        const std::vector<Eigen::Vector3d>& points_in_world,
                                        const std::vector<Eigen::Vector2d>& px,
                                        const std::vector<double>& sigma_px, uint32_t seed);

}  // namespace evp::slam
