#pragma once
/// Refinement of a loop's similarity by reprojection in both keyframes (ORB-SLAM2's
/// OptimizeSim3). A 3D-3D fit (Umeyama) weighs every coordinate alike, but a monocular point's
/// depth is far less certain than its direction, so its scale is poor when the two keyframes
/// look at the same ground from nearly the same place; the reprojection errors weigh each
/// direction as the image measured it.

#include <Eigen/Core>

#include <vector>

#include "evp/slam/camera/pinhole_intrinsics.h"
#include "evp/slam/solve/sim3.h"

namespace evp::slam {

/// One matched pair: a point of keyframe 1 and one of keyframe 2, each in its camera's frame,
/// with the keypoints that observe them (pixels) and their inverse variances (1 / px^2).
struct Sim3Match {
  Eigen::Vector3d point_in_cam1;
  Eigen::Vector3d point_in_cam2;
  Eigen::Vector2d pixel1_px;
  Eigen::Vector2d pixel2_px;
  double inv_sigma2_1 = 1.0;
  double inv_sigma2_2 = 1.0;
};

/// Options of RefineSim3.
struct Sim3RefineOptions {
  int iterations = 10;       ///< Levenberg-Marquardt iterations per round (ORB-SLAM2: 5 + 5)
  int rounds = 2;            ///< solve, drop outliers, solve again
  double huber_chi2 = 10.0;  ///< ORB-SLAM2's OptimizeSim3 threshold (chi2, 2 dof)
  double outlier_chi2 = 10.0;
  bool estimate_scale = true;  ///< false: SE(3)
};

/// Result: the refined cam1_from_cam2 and which matches are inliers in both images.
struct Sim3RefineResult {
  bool success = false;
  Sim3 cam1_from_cam2;
  std::vector<bool> inlier;
  int num_inliers = 0;
};

/// Minimises the reprojection of S * p2 in image 1 and S^-1 * p1 in image 2 (Huber), from
/// `initial`; fails on non-finite input or fewer than 3 matches. Pure.
Sim3RefineResult RefineSim3(const Sim3RefineOptions& options, const PinholeIntrinsics& k1,
                            const PinholeIntrinsics& k2, const std::vector<Sim3Match>& matches,
                            const Sim3& initial);

}  // namespace evp::slam
