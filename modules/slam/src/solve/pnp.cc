#include "evp/slam/solve/pnp.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "evp/slam/optimize/pose_optimizer.h"

namespace evp::slam {
namespace {

Eigen::Isometry3d ToIsometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat rmat;
  cv::Rodrigues(rvec, rmat);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  cv::cv2eigen(rmat, r);
  cv::cv2eigen(tvec, t);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = r;
  pose.translation() = t;
  return pose;
}

int CountInliers(const PinholeIntrinsics& k, const Eigen::Isometry3d& pose,
                 const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector2d>& px,
                 const std::vector<double>& inv_sigma2, double chi2, std::vector<bool>* inliers) {
  int count = 0;
  inliers->assign(points.size(), false);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = pose * points[i];
    if (!(p.z() > 1e-9)) continue;
    if ((k.Project(p) - px[i]).squaredNorm() * inv_sigma2[i] < chi2) {
      (*inliers)[i] = true;
      ++count;
    }
  }
  return count;
}

}  // namespace

std::optional<PnpResult> SolvePnpRansac(const PnpOptions& options,
                                        const PinholeIntrinsics& intrinsics,
                                        const std::vector<Eigen::Vector3d>& points_in_world,
                                        const std::vector<Eigen::Vector2d>& px,
                                        const std::vector<double>& sigma_px, uint32_t seed) {
  const int n = static_cast<int>(points_in_world.size());
  if (n < 4 || px.size() != points_in_world.size() ||
      (!sigma_px.empty() && sigma_px.size() != px.size()) || !(intrinsics.fx > 0) ||
      !(intrinsics.fy > 0) || !std::isfinite(intrinsics.cx) || !std::isfinite(intrinsics.cy)) {
    return std::nullopt;
  }
  std::vector<double> inv_sigma2(n, 1.0);
  for (int i = 0; i < n; ++i) {
    if (!points_in_world[i].allFinite() || !px[i].allFinite()) return std::nullopt;
    if (!sigma_px.empty()) {
      if (!(sigma_px[i] > 0) || !std::isfinite(sigma_px[i])) return std::nullopt;
      inv_sigma2[i] = 1.0 / (sigma_px[i] * sigma_px[i]);
    }
  }
  cv::Mat k = (cv::Mat_<double>(3, 3) << intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy,
               intrinsics.cy, 0, 0, 1);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, n - 1);

  std::optional<Eigen::Isometry3d> best_pose;
  int best_count = 0;
  std::vector<bool> inliers, best_inliers;
  int needed = options.max_iterations;
  std::vector<cv::Point3d> obj(3);
  std::vector<cv::Point2d> img(3);
  for (int it = 0; it < std::min(needed, options.max_iterations); ++it) {
    int idx[3];
    idx[0] = pick(rng);
    do idx[1] = pick(rng); while (idx[1] == idx[0]);
    do idx[2] = pick(rng); while (idx[2] == idx[0] || idx[2] == idx[1]);
    for (int j = 0; j < 3; ++j) {
      const auto& p = points_in_world[idx[j]];
      obj[j] = cv::Point3d(p.x(), p.y(), p.z());
      img[j] = cv::Point2d(px[idx[j]].x(), px[idx[j]].y());
    }
    std::vector<cv::Mat> rvecs, tvecs;
    int num_solutions = 0;
    try {
      num_solutions = cv::solveP3P(obj, img, k, cv::noArray(), rvecs, tvecs, cv::SOLVEPNP_AP3P);
    } catch (const cv::Exception&) {
      continue;  // degenerate sample
    }
    for (int s = 0; s < num_solutions; ++s) {
      const Eigen::Isometry3d pose = ToIsometry(rvecs[s], tvecs[s]);
      if (!pose.matrix().allFinite()) continue;
      const int count =
          CountInliers(intrinsics, pose, points_in_world, px, inv_sigma2, options.inlier_chi2,
                       &inliers);
      if (count > best_count) {
        best_count = count;
        best_pose = pose;
        best_inliers = inliers;
        const double w = static_cast<double>(count) / n;
        const double denom = std::log(1.0 - std::pow(w, 3));
        if (denom < 0) {
          needed = static_cast<int>(std::ceil(std::log(1.0 - options.confidence) / denom));
        }
      }
    }
  }
  if (!best_pose || best_count < 4) return std::nullopt;

  // EPnP on the inliers as a second candidate start.
  if (best_count >= 6) {
    std::vector<cv::Point3d> o;
    std::vector<cv::Point2d> q;
    for (int i = 0; i < n; ++i) {
      if (!best_inliers[i]) continue;
      o.emplace_back(points_in_world[i].x(), points_in_world[i].y(), points_in_world[i].z());
      q.emplace_back(px[i].x(), px[i].y());
    }
    cv::Mat rvec, tvec;
    bool ok = false;
    try {
      ok = cv::solvePnP(o, q, k, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_EPNP);
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (ok) {
      const Eigen::Isometry3d pose = ToIsometry(rvec, tvec);
      const int count = pose.matrix().allFinite()
                            ? CountInliers(intrinsics, pose, points_in_world, px, inv_sigma2,
                                           options.inlier_chi2, &inliers)
                            : 0;
      if (count > best_count) {
        best_count = count;
        best_pose = pose;
        best_inliers = inliers;
      }
    }
  }

  PnpResult out;
  out.cam_from_world = *best_pose;
  out.inliers = best_inliers;
  out.num_inliers = best_count;
  if (options.refine) {
    std::vector<PoseObservation> obs(n);
    std::vector<bool> initial_outliers(n);
    for (int i = 0; i < n; ++i) {
      obs[i] = {points_in_world[i], px[i], inv_sigma2[i]};
      initial_outliers[i] = !best_inliers[i];
    }
    PoseOptimizerOptions po;
    po.outlier_chi2 = options.inlier_chi2;
    po.min_observations = 3;
    const auto refined = OptimizePose(po, intrinsics, *best_pose, obs, &initial_outliers);
    if (refined && refined->num_inliers >= best_count) {
      out.cam_from_world = refined->cam_from_world;
      out.num_inliers = refined->num_inliers;
      for (int i = 0; i < n; ++i) out.inliers[i] = !refined->outliers[i];
    }
  }
  if (out.num_inliers < options.min_inliers) return std::nullopt;
  return out;
}

}  // namespace evp::slam
