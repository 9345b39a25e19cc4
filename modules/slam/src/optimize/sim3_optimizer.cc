#include "evp/slam/optimize/sim3_optimizer.h"

#include <ceres/ceres.h>

#include <cmath>

namespace evp::slam {
namespace {

// Parameters: q (x y z w), t, log s of cam1_from_cam2. Residual (4): image 1, then image 2.
struct TwoViewSim3Cost {
  TwoViewSim3Cost(const PinholeIntrinsics& k1, const PinholeIntrinsics& k2, const Sim3Match& m)
      : k1(k1), k2(k2), m(m), w1(std::sqrt(m.inv_sigma2_1)), w2(std::sqrt(m.inv_sigma2_2)) {}

  template <class T>
  bool operator()(const T* q, const T* t, const T* l, T* r) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    Eigen::Map<const Eigen::Quaternion<T>> Q(q);
    Eigen::Map<const V3> Tt(t);
    const T s = exp(l[0]);
    const V3 in1 = s * (Q * m.point_in_cam2.cast<T>()) + Tt;
    const V3 in2 = (Q.conjugate() * (m.point_in_cam1.cast<T>() - Tt)) / s;
    if (in1.z() <= T(0) || in2.z() <= T(0)) {
      for (int i = 0; i < 4; ++i) r[i] = T(0);
      return true;  // behind a camera: classified as an outlier afterwards
    }
    T p1[2], p2[2];
    k1.Project(in1.data(), p1);
    k2.Project(in2.data(), p2);
    r[0] = T(w1) * (p1[0] - T(m.pixel1_px.x()));
    r[1] = T(w1) * (p1[1] - T(m.pixel1_px.y()));
    r[2] = T(w2) * (p2[0] - T(m.pixel2_px.x()));
    r[3] = T(w2) * (p2[1] - T(m.pixel2_px.y()));
    return true;
  }

  PinholeIntrinsics k1, k2;
  Sim3Match m;
  double w1, w2;
};

// chi2 of a match in each image under s; false if behind a camera.
bool Chi2(const PinholeIntrinsics& k1, const PinholeIntrinsics& k2, const Sim3Match& m,
          const Sim3& s, double* c1, double* c2) {
  const Eigen::Vector3d in1 = s * m.point_in_cam2;
  const Eigen::Vector3d in2 = s.Inverse() * m.point_in_cam1;
  if (in1.z() <= 0 || in2.z() <= 0) return false;
  *c1 = (k1.Project(in1) - m.pixel1_px).squaredNorm() * m.inv_sigma2_1;
  *c2 = (k2.Project(in2) - m.pixel2_px).squaredNorm() * m.inv_sigma2_2;
  return true;
}

}  // namespace

Sim3RefineResult RefineSim3(const Sim3RefineOptions& o, const PinholeIntrinsics& k1,
                            const PinholeIntrinsics& k2, const std::vector<Sim3Match>& matches,
                            const Sim3& initial) {
  Sim3RefineResult out;
  out.cam1_from_cam2 = initial;
  out.inlier.assign(matches.size(), false);
  if (matches.size() < 3 || !(initial.scale > 0) || !std::isfinite(initial.scale) ||
      !initial.rotation.allFinite() || !initial.translation.allFinite()) {
    return out;
  }
  for (const auto& m : matches) {
    if (!m.point_in_cam1.allFinite() || !m.point_in_cam2.allFinite() || !m.pixel1_px.allFinite() ||
        !m.pixel2_px.allFinite() || !(m.inv_sigma2_1 > 0) || !(m.inv_sigma2_2 > 0)) {
      return out;
    }
  }
  // One buffer: q, t, log s.
  double v[8];
  Eigen::Map<Eigen::Vector4d> q0(v);
  Eigen::Map<Eigen::Vector3d> t0(v + 4);
  q0 = Eigen::Quaterniond(initial.rotation).normalized().coeffs();
  t0 = initial.translation;
  v[7] = std::log(initial.scale);
  std::vector<bool> active(matches.size(), true);
  const auto current = [&] {
    Sim3 s;
    s.rotation = Eigen::Quaterniond(v[3], v[0], v[1], v[2]).normalized().toRotationMatrix();
    s.translation = Eigen::Map<const Eigen::Vector3d>(v + 4);
    s.scale = std::exp(v[7]);
    return s;
  };
  for (int round = 0; round < o.rounds; ++round) {
    ceres::Problem problem;
    int used = 0;
    for (std::size_t i = 0; i < matches.size(); ++i) {
      if (!active[i]) continue;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<TwoViewSim3Cost, 4, 4, 3, 1>(
              new TwoViewSim3Cost(k1, k2, matches[i])),
          new ceres::HuberLoss(std::sqrt(o.huber_chi2)), v, v + 4, v + 7);
      ++used;
    }
    if (used < 3) return out;
    problem.SetManifold(v, new ceres::EigenQuaternionManifold);
    if (!o.estimate_scale) problem.SetParameterBlockConstant(v + 7);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = o.iterations;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) return out;
    const Sim3 s = current();
    for (std::size_t i = 0; i < matches.size(); ++i) {
      double c1 = 0, c2 = 0;
      active[i] = Chi2(k1, k2, matches[i], s, &c1, &c2) && c1 <= o.outlier_chi2 &&
                  c2 <= o.outlier_chi2;
    }
  }
  out.cam1_from_cam2 = current();
  out.inlier = active;
  for (bool a : active) out.num_inliers += a;
  out.success = out.num_inliers >= 3 && std::isfinite(out.cam1_from_cam2.scale);
  return out;
}

}  // namespace evp::slam
