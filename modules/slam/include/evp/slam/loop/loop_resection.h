#pragma once
/// The loop transform by resection: the current keyframe's pose in the loop's map from every
/// loop point it sees (motion-only BA, as the tracker does each frame), and, for a map up to
/// scale, the scale between the two maps as the median ratio of the depths of the keypoints
/// seen in both. A 3D-3D fit (Umeyama) of two monocular maps seen from nearly the same place
/// (a loop) is poorly conditioned: depth errors and the translation-rotation ambiguity of a
/// camera looking down at flat ground leave its transform off by more than the drift it
/// corrects. The resection uses hundreds of 2D-3D matches where the 3D-3D fit uses tens.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/camera/pinhole_intrinsics.h"
#include "evp/slam/optimize/pose_optimizer.h"
#include "evp/slam/solve/sim3.h"

namespace evp::slam {

/// Options of ResectLoop.
struct LoopResectionOptions {
  PoseOptimizerOptions pose;  ///< the motion-only BA (defaults: the tracker's)
  int min_inliers = 20;       ///< 2D-3D inliers of the resection, count
  int min_scale_pairs = 20;   ///< keypoints with a point in both maps, for the scale, count

  template <class V>
  void Fields(V& v) {
    v("pose", pose, "");
    v("min_inliers", min_inliers, "count");
    v("min_scale_pairs", min_scale_pairs, "count");
  }
  void Check() const {
    try {
      pose.Check();
    } catch (const ConfigError& e) {
      throw ConfigError(std::string(e.what()) + " (in loop.resection.pose)");
    }
    EVP_CONFIG_CHECK(min_inliers >= 3, "loop.resection.min_inliers must be >= 3");
    EVP_CONFIG_CHECK(min_scale_pairs >= 1, "loop.resection.min_scale_pairs must be >= 1");
  }
};

/// One keypoint of the current keyframe matched to a loop point.
struct LoopObservation {
  PoseObservation loop;  ///< the loop map's point (loop map frame) and the keypoint
  /// The current map's point of the same keypoint (current map frame), when it has one.
  std::optional<Eigen::Vector3d> current_point_in_world;
};

/// Result of ResectLoop.
struct LoopResection {
  Sim3 loop_from_current;          ///< maps the current map's frame onto the loop map's
  Eigen::Isometry3d cam_from_loop = Eigen::Isometry3d::Identity();  ///< the resected pose
  std::vector<bool> inlier;        ///< per observation
  int num_inliers = 0;
  int scale_pairs = 0;             ///< inliers with a current point (used for the scale)
};

/// Resects the current keyframe (`cam_from_current`: its pose in the current map) over the loop
/// points in `observations`, starting from `initial` (e.g. a 3D-3D RANSAC fit). With
/// `estimate_scale` the similarity's scale is the median depth ratio loop / current over the
/// inliers that have a current point; otherwise 1. nullopt when the resection fails, keeps fewer
/// than min_inliers, or (with estimate_scale) has fewer than min_scale_pairs depth pairs. Pure.
std::optional<LoopResection> ResectLoop(const LoopResectionOptions& options,
                                        const PinholeIntrinsics& intrinsics,
                                        const Eigen::Isometry3d& cam_from_current,
                                        const Sim3& initial,
                                        const std::vector<LoopObservation>& observations,
                                        bool estimate_scale);

}  // namespace evp::slam
