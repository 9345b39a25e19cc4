#include "evp/slam/loop/loop_resection.h"

#include <algorithm>
#include <cmath>

#include "evp/slam/loop/sim3_poses.h"

namespace evp::slam {

std::optional<LoopResection> ResectLoop(const LoopResectionOptions& options,
                                        const PinholeIntrinsics& intrinsics,
                                        const Eigen::Isometry3d& cam_from_current,
                                        const Sim3& initial,
                                        const std::vector<LoopObservation>& observations,
                                        bool estimate_scale) {
  if (!(initial.scale > 0) || !std::isfinite(initial.scale) || !initial.rotation.allFinite() ||
      !initial.translation.allFinite() || !cam_from_current.matrix().allFinite()) {
    return std::nullopt;
  }
  // The initial pose in the loop map: the camera moved rigidly with the similarity.
  const Eigen::Isometry3d start = MoveRigid(cam_from_current, initial);
  std::vector<PoseObservation> obs;
  obs.reserve(observations.size());
  for (const auto& o : observations) obs.push_back(o.loop);
  const auto res = OptimizePose(options.pose, intrinsics, start, obs);
  if (!res || res->num_inliers < options.min_inliers) return std::nullopt;

  LoopResection out;
  out.cam_from_loop = res->cam_from_world;
  out.inlier.resize(observations.size());
  std::vector<double> ratios;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    out.inlier[i] = !res->outliers[i];
    out.num_inliers += out.inlier[i];
    const auto& cur = observations[i].current_point_in_world;
    if (!out.inlier[i] || !cur || !cur->allFinite()) continue;
    const double depth_current = (cam_from_current * *cur).z();
    const double depth_loop = (res->cam_from_world * observations[i].loop.point_in_world).z();
    if (depth_current > 0 && depth_loop > 0) ratios.push_back(depth_loop / depth_current);
  }
  out.scale_pairs = static_cast<int>(ratios.size());
  // x_loop = cam_from_loop^-1 * (scale * (cam_from_current * x_current)).
  Sim3 scaling;
  if (estimate_scale) {
    if (out.scale_pairs < options.min_scale_pairs) return std::nullopt;
    std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
    scaling.scale = ratios[ratios.size() / 2];
  }
  out.loop_from_current = ToSim3(out.cam_from_loop).Inverse() * scaling * ToSim3(cam_from_current);
  return out;
}

}  // namespace evp::slam
