#include "evp/slam/optimize/pose_optimizer.h"

#include <Eigen/Cholesky>

#include <cmath>

namespace evp::slam {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + Skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// Whitened residual of observation `o` at pose (r, t); false if behind the camera.
bool Residual(const PinholeIntrinsics& k, const Eigen::Matrix3d& r, const Eigen::Vector3d& t,
              const PoseObservation& o, Eigen::Vector3d* p_cam, Eigen::Vector2d* e) {
  *p_cam = r * o.point_in_world + t;
  if (!(p_cam->z() > 1e-9)) return false;
  *e = std::sqrt(o.inv_sigma2) * (k.Project(*p_cam) - o.pixel_px);
  return true;
}

double RobustCost(double chi2, bool robust, double delta) {
  if (!robust) return chi2;
  const double r = std::sqrt(chi2);
  return r <= delta ? chi2 : 2.0 * delta * r - delta * delta;
}

// Total (robust) cost of the active observations plus the gravity prior's; +inf if an active
// observation is behind the camera.
double TotalCost(const PinholeIntrinsics& k, const Eigen::Matrix3d& r, const Eigen::Vector3d& t,
                 const std::vector<PoseObservation>& obs, const std::vector<bool>& active,
                 bool robust, double delta, const GravityPrior* gravity) {
  double cost = gravity ? GravityResidual(r, *gravity).squaredNorm() : 0.0;
  Eigen::Vector3d p;
  Eigen::Vector2d e;
  for (size_t i = 0; i < obs.size(); ++i) {
    if (!active[i]) continue;
    if (!Residual(k, r, t, obs[i], &p, &e)) return std::numeric_limits<double>::infinity();
    cost += RobustCost(e.squaredNorm(), robust, delta);
  }
  return cost;
}

// Levenberg-Marquardt on (R, t) with the left update R <- Exp(w) R, t <- Exp(w) t + v.
void MinimizeRound(const PinholeIntrinsics& k, const std::vector<PoseObservation>& obs,
                   const std::vector<bool>& active, bool robust, double delta, int iterations,
                   const GravityPrior* gravity, Eigen::Matrix3d* r, Eigen::Vector3d* t) {
  double lambda = 1e-6;
  double cost = TotalCost(k, *r, *t, obs, active, robust, delta, gravity);
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    Eigen::Vector3d p;
    Eigen::Vector2d e;
    for (size_t i = 0; i < obs.size(); ++i) {
      if (!active[i]) continue;
      if (!Residual(k, *r, *t, obs[i], &p, &e)) continue;
      const double chi2 = e.squaredNorm();
      double w = 1.0;
      if (robust) {
        const double norm = std::sqrt(chi2);
        if (norm > delta) w = delta / norm;
      }
      Eigen::Matrix<double, 3, 6> dp;
      dp.leftCols<3>() = -Skew(p);
      dp.rightCols<3>().setIdentity();
      const Eigen::Matrix<double, 2, 6> j = std::sqrt(obs[i].inv_sigma2) * k.ProjectJacobian(p) * dp;
      h.noalias() += w * j.transpose() * j;
      b.noalias() += w * j.transpose() * e;
    }
    if (gravity) {  // rotation only
      const Eigen::Matrix3d jg = GravityResidualJacobian(*r, *gravity);
      h.topLeftCorner<3, 3>().noalias() += jg.transpose() * jg;
      b.head<3>().noalias() += jg.transpose() * GravityResidual(*r, *gravity);
    }
    bool accepted = false;
    for (int attempt = 0; attempt < 6 && !accepted; ++attempt) {
      Eigen::Matrix<double, 6, 6> hd = h;
      hd.diagonal() += lambda * (h.diagonal().array() + 1e-9).matrix();
      const Eigen::Matrix<double, 6, 1> step = hd.ldlt().solve(-b);
      if (!step.allFinite()) break;
      const Eigen::Matrix3d dr = ExpSo3(step.head<3>());
      const Eigen::Matrix3d r_new = dr * *r;
      const Eigen::Vector3d t_new = dr * *t + step.tail<3>();
      const double cost_new = TotalCost(k, r_new, t_new, obs, active, robust, delta, gravity);
      if (cost_new <= cost) {
        *r = r_new;
        *t = t_new;
        const bool small = step.squaredNorm() < 1e-14 || cost - cost_new < 1e-6 * cost;
        cost = cost_new;
        lambda = std::max(lambda * 0.1, 1e-9);
        accepted = true;
        if (small) return;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) return;
  }
}

}  // namespace

std::optional<PoseOptimizationResult> OptimizePose(
    const PoseOptimizerOptions& options, const PinholeIntrinsics& intrinsics,
    const Eigen::Isometry3d& initial_cam_from_world,
    const std::vector<PoseObservation>& observations,
    const std::vector<bool>* initial_outliers, const GravityPrior* gravity) {
  const size_t n = observations.size();
  if (!initial_cam_from_world.matrix().allFinite() ||
      (initial_outliers && initial_outliers->size() != n) || !(intrinsics.fx > 0) ||
      (gravity && !(gravity->down_in_cam.allFinite() && gravity->sigma_rad > 0)) ||
      !(intrinsics.fy > 0)) {
    return std::nullopt;
  }
  std::vector<bool> valid(n, false);
  int num_valid = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto& o = observations[i];
    valid[i] = o.point_in_world.allFinite() && o.pixel_px.allFinite() && o.inv_sigma2 > 0 &&
               std::isfinite(o.inv_sigma2);
    if (valid[i]) ++num_valid;
  }
  if (num_valid < 3) return std::nullopt;

  Eigen::Matrix3d r = initial_cam_from_world.linear();
  Eigen::Vector3d t = initial_cam_from_world.translation();
  std::vector<bool> outlier(n, false);
  for (size_t i = 0; i < n; ++i) {
    outlier[i] = !valid[i] || (initial_outliers && (*initial_outliers)[i]);
  }
  const double delta = std::sqrt(options.huber_chi2);
  std::vector<bool> active(n);
  int num_inliers = 0;
  for (int round = 0; round < options.rounds; ++round) {
    // Active: not an outlier and in front of the camera now (so the round starts finite; a step
    // moving an active point behind the camera is rejected).
    for (size_t i = 0; i < n; ++i) {
      active[i] = !outlier[i] && (r * observations[i].point_in_world + t).z() > 1e-9;
    }
    const bool robust = round < options.robust_rounds;
    MinimizeRound(intrinsics, observations, active, robust, delta, options.iterations_per_round,
                  gravity, &r, &t);
    // Re-classify every observation at the new pose.
    num_inliers = 0;
    Eigen::Vector3d p;
    Eigen::Vector2d e;
    for (size_t i = 0; i < n; ++i) {
      if (!valid[i]) continue;
      const bool in_front = Residual(intrinsics, r, t, observations[i], &p, &e);
      outlier[i] = !in_front || e.squaredNorm() > options.outlier_chi2;
      if (!outlier[i]) ++num_inliers;
    }
    if (num_inliers < options.min_observations) break;
  }
  // Exp(w) R updates accumulate rounding: return an exactly orthonormal rotation.
  r = Eigen::Quaterniond(r).normalized().toRotationMatrix();
  PoseOptimizationResult out;
  out.cam_from_world.linear() = r;
  out.cam_from_world.translation() = t;
  out.outliers = outlier;
  out.num_inliers = num_inliers;
  double sum = 0.0;
  Eigen::Vector3d p;
  Eigen::Vector2d e;
  for (size_t i = 0; i < n; ++i) {
    if (!outlier[i] && Residual(intrinsics, r, t, observations[i], &p, &e)) sum += e.squaredNorm();
  }
  out.inlier_rms_px = num_inliers > 0 ? std::sqrt(sum / num_inliers) : 0.0;
  if (!out.cam_from_world.matrix().allFinite()) return std::nullopt;
  return out;
}

}  // namespace evp::slam
