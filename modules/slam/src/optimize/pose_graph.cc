#include "evp/slam/optimize/pose_graph.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

namespace evp::slam {
namespace {

// Residual of one edge: rotation and translation error of T_i * T_j^-1 against i_from_j,
// expressed in frame i, whitened.
struct RelativePoseCost {
  RelativePoseCost(const Eigen::Isometry3d& i_from_j, double rot_w, double trans_w)
      : q_ij(i_from_j.linear()), t_ij(i_from_j.translation()), rot_w(rot_w), trans_w(trans_w) {}

  template <class T>
  bool operator()(const T* qi, const T* ti, const T* qj, const T* tj, T* r) const {
    using Q = Eigen::Quaternion<T>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    Eigen::Map<const Q> Qi(qi), Qj(qj);
    Eigen::Map<const V3> Ti(ti), Tj(tj);
    const Q q_pred = Qi * Qj.conjugate();
    const V3 t_pred = Ti - q_pred * Tj;
    const Q q_err = q_ij.cast<T>().conjugate() * q_pred;
    const V3 t_err = t_pred - t_ij.cast<T>();
    r[0] = T(2.0 * rot_w) * q_err.x();
    r[1] = T(2.0 * rot_w) * q_err.y();
    r[2] = T(2.0 * rot_w) * q_err.z();
    r[3] = T(trans_w) * t_err.x();
    r[4] = T(trans_w) * t_err.y();
    r[5] = T(trans_w) * t_err.z();
    return true;
  }

  Eigen::Quaterniond q_ij;
  Eigen::Vector3d t_ij;
  double rot_w, trans_w;
};

bool Finite(const Eigen::Isometry3d& p) { return p.matrix().allFinite(); }

}  // namespace

PoseGraphResult OptimizePoseGraph(const PoseGraphOptions& options,
                                  const std::vector<PoseGraphNode>& nodes,
                                  const std::vector<PoseGraphEdge>& edges) {
  PoseGraphResult out;
  out.nodes = nodes;
  const int n = static_cast<int>(nodes.size());
  for (const auto& node : nodes) {
    if (!Finite(node.cam_from_world)) return out;
  }
  for (const auto& e : edges) {
    if (e.i < 0 || e.i >= n || e.j < 0 || e.j >= n || e.i == e.j || !Finite(e.i_from_j) ||
        !(e.weight > 0)) {
      return out;
    }
  }
  std::vector<Eigen::Quaterniond> q(n);
  std::vector<Eigen::Vector3d> t(n);
  for (int k = 0; k < n; ++k) {
    q[k] = Eigen::Quaterniond(nodes[k].cam_from_world.linear()).normalized();
    t[k] = nodes[k].cam_from_world.translation();
  }
  ceres::Problem problem;
  for (const auto& e : edges) {
    const double w = std::sqrt(e.weight);
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseCost, 6, 4, 3, 4, 3>(
        new RelativePoseCost(e.i_from_j, w / options.rotation_sigma_rad,
                             w / options.translation_sigma_m));
    problem.AddResidualBlock(cost, nullptr, q[e.i].coeffs().data(), t[e.i].data(),
                             q[e.j].coeffs().data(), t[e.j].data());
  }
  for (int k = 0; k < n; ++k) {
    if (!problem.HasParameterBlock(q[k].coeffs().data())) continue;
    problem.SetManifold(q[k].coeffs().data(), new ceres::EigenQuaternionManifold);
    if (nodes[k].fixed) {
      problem.SetParameterBlockConstant(q[k].coeffs().data());
      problem.SetParameterBlockConstant(t[k].data());
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  }
  so.max_num_iterations = options.max_iterations;
  if (options.max_time_s > 0) so.max_solver_time_in_seconds = options.max_time_s;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.success = summary.IsSolutionUsable();
  if (!out.success) return out;
  for (int k = 0; k < n; ++k) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = q[k].normalized().toRotationMatrix();
    p.translation() = t[k];
    out.nodes[k].cam_from_world = p;
  }
  return out;
}

}  // namespace evp::slam
