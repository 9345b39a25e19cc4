#pragma once
/// Local and global bundle adjustment (Ceres) over a value-type problem: copy the keyframes,
/// points and observations out of the map, optimize (no lock needed), write the result back.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/camera/pinhole_intrinsics.h"
#include "evp/slam/optimize/gravity_prior.h"

namespace evp::slam {

/// Options of LocalBundleAdjustment / GlobalBundleAdjustment (defaults: ORB-SLAM2).
struct BundleAdjustmentOptions {
  int max_iterations_first = 5;    ///< LM iterations of phase 1 (with all observations)
  int max_iterations_second = 10;  ///< LM iterations of phase 2 (outliers removed)
  bool drop_outliers = true;       ///< run phase 2: drop outliers, re-optimize
  double huber_chi2 = 5.991;       ///< Huber threshold: delta = sqrt(huber_chi2), chi2
  double outlier_chi2 = 5.991;     ///< observation outlier when chi2 > this (or depth <= 0)
  double max_time_s = 0.0;         ///< wall-time budget of the whole call, 0 = none, s
  int num_threads = 1;             ///< Ceres threads, count

  template <class V>
  void Fields(V& v) {
    v("max_iterations_first", max_iterations_first, "count");
    v("max_iterations_second", max_iterations_second, "count");
    v("drop_outliers", drop_outliers, "");
    v("huber_chi2", huber_chi2, "chi2");
    v("outlier_chi2", outlier_chi2, "chi2");
    v("max_time_s", max_time_s, "s");
    v("num_threads", num_threads, "count");
  }
  void Check() const {
    EVP_CONFIG_CHECK(max_iterations_first >= 1, "max_iterations_first must be >= 1");
    EVP_CONFIG_CHECK(max_iterations_second >= 0, "max_iterations_second must be >= 0");
    EVP_CONFIG_CHECK(huber_chi2 > 0, "huber_chi2 must be > 0");
    EVP_CONFIG_CHECK(outlier_chi2 > 0, "outlier_chi2 must be > 0");
    EVP_CONFIG_CHECK(max_time_s >= 0, "max_time_s must be >= 0");
    EVP_CONFIG_CHECK(num_threads >= 1, "num_threads must be >= 1");
  }
};

/// A keyframe of the problem.
struct BaKeyframe {
  int64_t id = -1;  ///< caller's id (e.g. KeyFrameId::value), carried through
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  bool fixed = false;  ///< held constant (ORB-SLAM: covisible keyframes outside the local set)
  std::optional<GravityPrior> gravity;  ///< tilt prior from attitude telemetry (free keyframes)
};

/// A point of the problem.
struct BaPoint {
  int64_t id = -1;  ///< caller's id (e.g. MapPointId::value), carried through
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  bool fixed = false;  ///< held constant
};

/// An observation of points[point_index] in keyframes[keyframe_index].
struct BaObservation {
  int keyframe_index = -1;  ///< index into BundleProblem::keyframes
  int point_index = -1;     ///< index into BundleProblem::points
  Eigen::Vector2d pixel_px = Eigen::Vector2d::Zero();  ///< undistorted keypoint, px
  double inv_sigma2 = 1.0;  ///< 1 / sigma^2 of the keypoint's level, 1/px^2
};

/// Keyframes, points and observations of one bundle adjustment; one camera for all keyframes.
struct BundleProblem {
  PinholeIntrinsics intrinsics;
  std::vector<BaKeyframe> keyframes;
  std::vector<BaPoint> points;
  std::vector<BaObservation> observations;
};

/// Result: the problem's keyframes and points (same order and ids) with optimized values.
struct BundleAdjustmentResult {
  bool success = false;              ///< false if the problem was invalid or Ceres failed
  bool aborted = false;              ///< stopped by `abort` or the time budget
  std::vector<BaKeyframe> keyframes;  ///< optimized (fixed ones unchanged)
  std::vector<BaPoint> points;        ///< optimized (fixed / unobserved ones unchanged)
  std::vector<int> outlier_observations;  ///< indices into observations: chi2 > outlier_chi2
                                          ///< or depth <= 0 at the end; the caller erases them
  double initial_rms_px = 0.0;  ///< RMS whitened reprojection error before (valid obs.)
  double final_rms_px = 0.0;    ///< ... after, over the inlier observations
  int iterations = 0;           ///< LM iterations run in total
};

/// Local BA: keyframes flagged `fixed` are held constant, the others and all points are
/// optimized. Phase 1 with Huber over all observations, then (drop_outliers) observations with
/// chi2 > outlier_chi2 or negative depth are removed and phase 2 re-optimizes. `abort` (may be
/// null) is polled between iterations: setting it from another thread (e.g. the tracker inserting
/// a keyframe) stops early, keeping the best state so far. Invalid indices, non-finite values
/// -> success = false, inputs returned unchanged. Called by the local-mapping thread.
BundleAdjustmentResult LocalBundleAdjustment(const BundleAdjustmentOptions& options,
                                             const BundleProblem& problem,
                                             const std::atomic<bool>* abort = nullptr);

/// Global BA (initial map, after loop closing): as LocalBundleAdjustment, but every keyframe is
/// free except keyframes[0] (the `fixed` flags are ignored).
BundleAdjustmentResult GlobalBundleAdjustment(const BundleAdjustmentOptions& options,
                                              const BundleProblem& problem,
                                              const std::atomic<bool>* abort = nullptr);

}  // namespace evp::slam
