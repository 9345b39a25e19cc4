#pragma once
/// Pose-graph optimisation (ORB-SLAM's OptimizeEssentialGraph): keyframe poses linked by
/// relative-pose edges (spanning tree, strong covisibility, loops), solved in Ceres. SE(3) with
/// the scale fixed (a metric map), or Sim(3) with a scale per keyframe (`estimate_scale`: a
/// monocular map whose scale drifted, closed by a loop measured as a similarity). A value-type
/// problem: copy out of the map, solve without a lock, write back.

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

#include "evp/common/options.h"

namespace evp::slam {

/// Options of OptimizePoseGraph.
struct PoseGraphOptions {
  int max_iterations = 20;          ///< Levenberg-Marquardt iterations (ORB-SLAM2: 20), count
  double rotation_sigma_rad = 0.01;      ///< edge rotation standard deviation, rad
  double translation_sigma_m = 0.05;     ///< edge translation standard deviation, m
  /// Sim(3): every free node also gets a scale (optimised as its logarithm); off: the scales
  /// stay as given (1 for a metric map) and edge scales must agree with them.
  bool estimate_scale = false;
  double log_scale_sigma = 0.01;    ///< edge scale standard deviation, of log(scale)
  double max_time_s = 0.0;          ///< wall-time budget, 0 = none, s

  template <class V>
  void Fields(V& v) {
    v("max_iterations", max_iterations, "count");
    v("rotation_sigma_rad", rotation_sigma_rad, "rad");
    v("translation_sigma_m", translation_sigma_m, "m");
    v("estimate_scale", estimate_scale, "");
    v("log_scale_sigma", log_scale_sigma, "log(scale)");
    v("max_time_s", max_time_s, "s");
  }
  void Check() const {
    EVP_CONFIG_CHECK(max_iterations >= 1, "pose_graph.max_iterations >= 1");
    EVP_CONFIG_CHECK(rotation_sigma_rad > 0 && translation_sigma_m > 0 && log_scale_sigma > 0,
                     "pose_graph: rotation_sigma_rad, translation_sigma_m and log_scale_sigma "
                     "must be > 0");
    EVP_CONFIG_CHECK(max_time_s >= 0, "pose_graph.max_time_s >= 0");
  }
};

/// A node: one keyframe's cam_from_world as a similarity, x_cam = scale * R * x_world + t
/// (R, t in cam_from_world; scale 1 = a rigid pose). The keyframe's rigid pose is then
/// [R | t / scale] and a point it anchors moves to x_world' = S'^-1 * S * x_world.
struct PoseGraphNode {
  int64_t id = -1;  ///< caller's id, carried through
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  bool fixed = false;
  double scale = 1.0;
};

/// An edge: the measured similarity cam_i_from_cam_j between nodes[i] and nodes[j]
/// (x_i = scale_i_from_j * R * x_j + t, R and t in i_from_j).
struct PoseGraphEdge {
  int i = -1, j = -1;  ///< indices into nodes
  Eigen::Isometry3d i_from_j = Eigen::Isometry3d::Identity();
  double weight = 1.0;  ///< multiplies the information (loop edges may count more)
  double scale_i_from_j = 1.0;
};

/// Result: the nodes with optimised poses (fixed ones unchanged), success and costs.
struct PoseGraphResult {
  bool success = false;
  std::vector<PoseGraphNode> nodes;
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
};

/// Minimises the sum over edges of the whitened error between the measured i_from_j and
/// S_i * S_j^-1: rotation, translation (in frame i) and, with estimate_scale, log(scale).
/// Invalid indices, non-finite poses or scales <= 0: success = false. Pure.
PoseGraphResult OptimizePoseGraph(const PoseGraphOptions& options,
                                  const std::vector<PoseGraphNode>& nodes,
                                  const std::vector<PoseGraphEdge>& edges);

}  // namespace evp::slam
