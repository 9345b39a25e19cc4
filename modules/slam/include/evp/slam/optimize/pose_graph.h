#pragma once
/// Pose-graph optimisation (ORB-SLAM's OptimizeEssentialGraph with the scale fixed, SE(3)):
/// keyframe poses linked by relative-pose edges (spanning tree, strong covisibility, loops),
/// solved in Ceres. A value-type problem: copy out of the map, solve without a lock, write back.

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
  double max_time_s = 0.0;          ///< wall-time budget, 0 = none, s

  template <class V>
  void Fields(V& v) {
    v("max_iterations", max_iterations, "count");
    v("rotation_sigma_rad", rotation_sigma_rad, "rad");
    v("translation_sigma_m", translation_sigma_m, "m");
    v("max_time_s", max_time_s, "s");
  }
  void Check() const {
    EVP_CONFIG_CHECK(max_iterations >= 1, "pose_graph.max_iterations >= 1");
    EVP_CONFIG_CHECK(rotation_sigma_rad > 0 && translation_sigma_m > 0, "pose_graph sigmas > 0");
    EVP_CONFIG_CHECK(max_time_s >= 0, "pose_graph.max_time_s >= 0");
  }
};

/// A node: one keyframe's cam_from_world.
struct PoseGraphNode {
  int64_t id = -1;  ///< caller's id, carried through
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  bool fixed = false;
};

/// An edge: the measured cam_i_from_cam_j between nodes[i] and nodes[j].
struct PoseGraphEdge {
  int i = -1, j = -1;  ///< indices into nodes
  Eigen::Isometry3d i_from_j = Eigen::Isometry3d::Identity();
  double weight = 1.0;  ///< multiplies the information (loop edges may count more)
};

/// Result: the nodes with optimised poses (fixed ones unchanged), success and costs.
struct PoseGraphResult {
  bool success = false;
  std::vector<PoseGraphNode> nodes;
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
};

/// Minimises sum over edges of |log(i_from_j^-1 * T_i * T_j^-1)|^2 (rotation and translation
/// whitened by the sigmas). Invalid indices or non-finite poses: success = false. Pure.
PoseGraphResult OptimizePoseGraph(const PoseGraphOptions& options,
                                  const std::vector<PoseGraphNode>& nodes,
                                  const std::vector<PoseGraphEdge>& edges);

}  // namespace evp::slam
