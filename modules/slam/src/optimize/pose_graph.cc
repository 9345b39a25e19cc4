#include "evp/slam/optimize/pose_graph.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <cmath>

namespace evp::slam {
namespace {

// Residual of one edge: rotation, translation (frame i) and log-scale error of the predicted
// S_i * S_j^-1 = (s_i / s_j, R_i R_j^T, t_i - (s_i / s_j) R_i R_j^T t_j) against i_from_j,
// whitened. Scales enter as logarithms (l = log s).
struct RelativeSimilarityCost {
  RelativeSimilarityCost(const Eigen::Isometry3d& i_from_j, double log_scale_ij, double rot_w,
                         double trans_w, double scale_w)
      : q_ij(i_from_j.linear()), t_ij(i_from_j.translation()), l_ij(log_scale_ij), rot_w(rot_w),
        trans_w(trans_w), scale_w(scale_w) {}

  template <class T>
  bool operator()(const T* qi, const T* ti, const T* li, const T* qj, const T* tj, const T* lj,
                  T* r) const {
    using Q = Eigen::Quaternion<T>;
    using V3 = Eigen::Matrix<T, 3, 1>;
    Eigen::Map<const Q> Qi(qi), Qj(qj);
    Eigen::Map<const V3> Ti(ti), Tj(tj);
    const T l_pred = li[0] - lj[0];
    const Q q_pred = Qi * Qj.conjugate();
    const V3 t_pred = Ti - exp(l_pred) * (q_pred * Tj);
    const Q q_err = q_ij.cast<T>().conjugate() * q_pred;
    const V3 t_err = t_pred - t_ij.cast<T>();
    r[0] = T(2.0 * rot_w) * q_err.x();
    r[1] = T(2.0 * rot_w) * q_err.y();
    r[2] = T(2.0 * rot_w) * q_err.z();
    r[3] = T(trans_w) * t_err.x();
    r[4] = T(trans_w) * t_err.y();
    r[5] = T(trans_w) * t_err.z();
    r[6] = T(scale_w) * (l_pred - T(l_ij));
    return true;
  }

  Eigen::Quaterniond q_ij;
  Eigen::Vector3d t_ij;
  double l_ij, rot_w, trans_w, scale_w;
};

bool Finite(const Eigen::Isometry3d& p) { return p.matrix().allFinite(); }

}  // namespace

PoseGraphResult OptimizePoseGraph(const PoseGraphOptions& options,
                                  const std::vector<PoseGraphNode>& nodes,
                                  const std::vector<PoseGraphEdge>& edges) {
  PoseGraphResult out;
  out.nodes = nodes;
  const int n = static_cast<int>(nodes.size());
  const auto positive = [](double s) { return std::isfinite(s) && s > 0; };
  for (const auto& node : nodes) {
    if (!Finite(node.cam_from_world) || !positive(node.scale)) return out;
  }
  for (const auto& e : edges) {
    if (e.i < 0 || e.i >= n || e.j < 0 || e.j >= n || e.i == e.j || !Finite(e.i_from_j) ||
        !(e.weight > 0) || !positive(e.scale_i_from_j)) {
      return out;
    }
  }
  // One buffer per node, [q (x y z w), t, log scale], in index order (Ceres orders blocks by
  // address: one buffer keeps the solve independent of the heap layout).
  constexpr int kNodeSize = 8;
  std::vector<double> v(kNodeSize * n);
  const auto q = [&](int k) { return &v[kNodeSize * k]; };
  const auto t = [&](int k) { return &v[kNodeSize * k + 4]; };
  const auto l = [&](int k) { return &v[kNodeSize * k + 7]; };
  for (int k = 0; k < n; ++k) {
    Eigen::Map<Eigen::Vector4d>(q(k)) =
        Eigen::Quaterniond(nodes[k].cam_from_world.linear()).normalized().coeffs();
    Eigen::Map<Eigen::Vector3d>(t(k)) = nodes[k].cam_from_world.translation();
    *l(k) = std::log(nodes[k].scale);
  }
  ceres::Problem problem;
  for (const auto& e : edges) {
    const double w = std::sqrt(e.weight);
    auto* cost = new ceres::AutoDiffCostFunction<RelativeSimilarityCost, 7, 4, 3, 1, 4, 3, 1>(
        new RelativeSimilarityCost(e.i_from_j, std::log(e.scale_i_from_j),
                                   w / options.rotation_sigma_rad,
                                   w / options.translation_sigma_m, w / options.log_scale_sigma));
    problem.AddResidualBlock(cost, nullptr, q(e.i), t(e.i), l(e.i), q(e.j), t(e.j), l(e.j));
  }
  for (int k = 0; k < n; ++k) {
    if (!problem.HasParameterBlock(q(k))) continue;
    problem.SetManifold(q(k), new ceres::EigenQuaternionManifold);
    if (nodes[k].fixed) {
      problem.SetParameterBlockConstant(q(k));
      problem.SetParameterBlockConstant(t(k));
    }
    if (nodes[k].fixed || !options.estimate_scale) problem.SetParameterBlockConstant(l(k));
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
    p.linear() = Eigen::Quaterniond(q(k)[3], q(k)[0], q(k)[1], q(k)[2]).normalized()
                     .toRotationMatrix();
    p.translation() = Eigen::Map<const Eigen::Vector3d>(t(k));
    out.nodes[k].cam_from_world = p;
    out.nodes[k].scale = std::exp(*l(k));
  }
  return out;
}

}  // namespace evp::slam
