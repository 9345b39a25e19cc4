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

// A monocular map's drift: each odometry edge is measured in a map whose scale has shrunk by
// 1 % per keyframe (and with a small rotation bias); the loop edge is the similarity between
// the last and the first keyframe as a Sim(3) loop detection measures it (their scale ratio
// included). The SE(3) graph cannot absorb the scale; the Sim(3) graph closes the circle.
TEST(PoseGraphTest, Sim3LoopEdgeRemovesScaleDrift) {
  const int n = 60;
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < n; ++k) truth.push_back(CircleCamFromWorld(k, n, 15.0));
  const auto local_scale = [](int k) { return std::pow(0.99, k); };
  Eigen::Isometry3d rot_bias = Eigen::Isometry3d::Identity();
  rot_bias.linear() = Eigen::AngleAxisd(0.002, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
  std::vector<PoseGraphNode> nodes(n);
  std::vector<PoseGraphEdge> edges;
  nodes[0] = {0, truth[0], true, 1.0};
  for (int k = 1; k < n; ++k) {
    Eigen::Isometry3d k_from_prev = rot_bias * truth[k] * truth[k - 1].inverse();
    k_from_prev.translation() *= local_scale(k);
    nodes[k] = {k, k_from_prev * nodes[k - 1].cam_from_world, false, 1.0};
    edges.push_back({k, k - 1, k_from_prev, 1.0, 1.0});
  }
  Eigen::Isometry3d loop = truth[n - 1] * truth[0].inverse();
  loop.translation() *= local_scale(n - 1);
  edges.push_back({n - 1, 0, loop, 1.0, local_scale(n - 1)});
  // Worst keyframe centre error; a node's centre is -R^T t / scale.
  auto error = [&](const std::vector<PoseGraphNode>& v) {
    double worst = 0;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector3d c = -(v[k].cam_from_world.linear().transpose() *
                                  v[k].cam_from_world.translation()) / v[k].scale;
      worst = std::max(worst, (c - truth[k].inverse().translation()).norm());
    }
    return worst;
  };
  PoseGraphOptions o;
  const PoseGraphResult se3 = OptimizePoseGraph(o, nodes, edges);
  o.estimate_scale = true;
  const PoseGraphResult sim3 = OptimizePoseGraph(o, nodes, edges);
  ASSERT_TRUE(se3.success);
  ASSERT_TRUE(sim3.success);
  const double before = error(nodes), after_se3 = error(se3.nodes), after_sim3 = error(sim3.nodes);
  std::printf("worst position error: drifted %.3f m, SE(3) graph %.3f m, Sim(3) graph %.3f m, "
              "last scale %.3f (drift %.3f)\n", before, after_se3, after_sim3,
              sim3.nodes[n - 1].scale, local_scale(n - 1));
  EXPECT_GT(before, 5.0);
  EXPECT_LT(after_sim3, 0.1 * before);
  EXPECT_LT(after_sim3, 0.25 * after_se3);
  // The scale of the last keyframe recovers the drift it was measured with (within 5 %).
  EXPECT_NEAR(sim3.nodes[n - 1].scale / local_scale(n - 1), 1.0, 0.05);
  for (const auto& node : se3.nodes) EXPECT_EQ(node.scale, 1.0);
  EXPECT_TRUE(sim3.nodes[0].cam_from_world.isApprox(truth[0], 1e-12));
  EXPECT_EQ(sim3.nodes[0].scale, 1.0);
}

TEST(PoseGraphTest, InvalidInputIsRejected) {
  std::vector<PoseGraphNode> nodes = {{0, Eigen::Isometry3d::Identity(), true},
                                      {1, Eigen::Isometry3d::Identity(), false}};
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 5, Eigen::Isometry3d::Identity(), 1.0}}).success);
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 0, Eigen::Isometry3d::Identity(), 1.0}}).success);
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 1, Eigen::Isometry3d::Identity(), 1.0, 0.0}}).success);
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 1, Eigen::Isometry3d::Identity(), 1.0, NAN}}).success);
  nodes[1].scale = -1.0;
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 1, Eigen::Isometry3d::Identity(), 1.0}}).success);
  nodes[1].scale = 1.0;
  nodes[1].cam_from_world.translation().x() = NAN;
  EXPECT_FALSE(OptimizePoseGraph(PoseGraphOptions(), nodes, {{0, 1, Eigen::Isometry3d::Identity(), 1.0}}).success);
}

}  // namespace
}  // namespace evp::slam
