// Pose-graph optimisation: a circle of keyframes whose odometry edges carry a small rotation
// and translation bias (drift) and one loop edge measured from the truth; the optimised poses
// must end much closer to the truth than the drifted chain.
#include "evp/slam/optimize/pose_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace evp::slam {
namespace {

Eigen::Isometry3d CircleCamFromWorld(int k, int n, double radius_m) {
  const double a = 2 * M_PI * k / n;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.linear() = (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  world_from_cam.translation() = Eigen::Vector3d(radius_m * std::cos(a), radius_m * std::sin(a), 10);
  return world_from_cam.inverse();
}

TEST(PoseGraphTest, LoopEdgeRemovesDrift) {
  const int n = 60;
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < n; ++k) truth.push_back(CircleCamFromWorld(k, n, 15.0));
  // Drifted odometry: each relative pose is off by a small rotation and translation.
  Eigen::Isometry3d bias = Eigen::Isometry3d::Identity();
  bias.linear() = Eigen::AngleAxisd(0.004, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  bias.translation() = Eigen::Vector3d(0.01, -0.008, 0.005);
  std::vector<PoseGraphNode> nodes(n);
  std::vector<PoseGraphEdge> edges;
  nodes[0] = {0, truth[0], true};
  for (int k = 1; k < n; ++k) {
    const Eigen::Isometry3d k_from_prev = bias * truth[k] * truth[k - 1].inverse();
    nodes[k] = {k, k_from_prev * nodes[k - 1].cam_from_world, false};
    edges.push_back({k, k - 1, k_from_prev, 1.0});
  }
  // The loop: the last keyframe seen from the first, as a relocalisation against it measures it.
  edges.push_back({n - 1, 0, truth[n - 1] * truth[0].inverse(), 1.0});
  auto error = [&](const std::vector<PoseGraphNode>& v) {
    double worst = 0;
    for (int k = 0; k < n; ++k) {
      worst = std::max(worst, (v[k].cam_from_world.inverse().translation() -
                               truth[k].inverse().translation()).norm());
    }
    return worst;
  };
  const double before = error(nodes);
  const PoseGraphResult r = OptimizePoseGraph(PoseGraphOptions(), nodes, edges);
  ASSERT_TRUE(r.success);
  const double after = error(r.nodes);
  std::printf("worst position error: drifted %.3f m, optimised %.3f m\n", before, after);
  EXPECT_GT(before, 0.5);
  EXPECT_LT(after, 0.25 * before);
  EXPECT_LT(r.final_cost, r.initial_cost);
  // The fixed node did not move.
  EXPECT_TRUE(r.nodes[0].cam_from_world.isApprox(truth[0], 1e-12));
}

TEST(PoseGraphTest, InvalidInputIsRejected) {
  std::vector<PoseGraphNode> nodes = {{0, Eigen::Isometry3d::Identity(), true},
                                      {1, Eigen::Isometry3d::Identity(), false}};
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 5, Eigen::Isometry3d::Identity(), 1.0}}).success);
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 0, Eigen::Isometry3d::Identity(), 1.0}}).success);
  nodes[1].cam_from_world.translation().x() = NAN;
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 1, Eigen::Isometry3d::Identity(), 1.0}}).success);
}

}  // namespace
}  // namespace evp::slam
