#pragma once
/// Motion-only bundle adjustment (ORB-SLAM's Optimizer::PoseOptimization): the camera pose from
/// fixed 3D points, rounds of robust Gauss-Newton with chi2 inlier/outlier classification.
/// Hand-written 6-dof Gauss-Newton (no Ceres): it runs on the tracking hot path.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/camera/pinhole_intrinsics.h"
#include "evp/slam/optimize/gravity_prior.h"

namespace evp::slam {

/// Options of OptimizePose (defaults: ORB-SLAM2).
struct PoseOptimizerOptions {
  int rounds = 4;                ///< classification rounds, count
  int iterations_per_round = 10; ///< Gauss-Newton iterations per round (at most), count
  int robust_rounds = 2;         ///< rounds using the Huber loss; later rounds are plain L2
  double huber_chi2 = 5.991;     ///< Huber threshold: delta = sqrt(huber_chi2) in whitened px
  double outlier_chi2 = 5.991;   ///< observation is an outlier when chi2 > this, chi2
  int min_observations = 10;     ///< stop early when fewer inliers remain, count

  template <class V>
  void Fields(V& v) {
    v("rounds", rounds, "count");
    v("iterations_per_round", iterations_per_round, "count");
    v("robust_rounds", robust_rounds, "count");
    v("huber_chi2", huber_chi2, "chi2");
    v("outlier_chi2", outlier_chi2, "chi2");
    v("min_observations", min_observations, "count");
  }
  void Check() const {
    EVP_CONFIG_CHECK(rounds >= 1, "pose optimizer rounds must be >= 1");
    EVP_CONFIG_CHECK(iterations_per_round >= 1, "iterations_per_round must be >= 1");
    EVP_CONFIG_CHECK(robust_rounds >= 0, "robust_rounds must be >= 0");
    EVP_CONFIG_CHECK(huber_chi2 > 0, "huber_chi2 must be > 0");
    EVP_CONFIG_CHECK(outlier_chi2 > 0, "outlier_chi2 must be > 0");
    EVP_CONFIG_CHECK(min_observations >= 3, "min_observations must be >= 3");
  }
};

/// One 2D-3D correspondence of the frame being tracked.
struct PoseObservation {
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  Eigen::Vector2d pixel_px = Eigen::Vector2d::Zero();  ///< undistorted keypoint, px
  double inv_sigma2 = 1.0;  ///< information: 1 / sigma^2 of the keypoint's level, 1/px^2
};

/// Result of OptimizePose.
struct PoseOptimizationResult {
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  std::vector<bool> outliers;  ///< one flag per observation, after the last round
  int num_inliers = 0;
  double inlier_rms_px = 0.0;  ///< RMS whitened reprojection error of the inliers
};

/// Optimizes `initial_cam_from_world` against `observations`. `initial_outliers` (optional,
/// same size) excludes observations from the first round, as ORB-SLAM's frame outlier flags do;
/// every observation is re-classified after each round (outliers may come back). Observations
/// behind the camera count as outliers. `gravity` (optional) adds the tilt prior of
/// gravity_prior.h to every round. nullopt if fewer than 3 finite observations, a non-finite
/// initial pose or prior. Pure, any thread. Typical cost: about 1 ms for 500 observations.
std::optional<PoseOptimizationResult> OptimizePose(
    const PoseOptimizerOptions& options, const PinholeIntrinsics& intrinsics,
    const Eigen::Isometry3d& initial_cam_from_world,
    const std::vector<PoseObservation>& observations,
    const std::vector<bool>* initial_outliers = nullptr, const GravityPrior* gravity = nullptr);

}  // namespace evp::slam
