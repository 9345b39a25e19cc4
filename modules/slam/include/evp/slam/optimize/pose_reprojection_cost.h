#pragma once
/// Ceres reprojection cost with a fixed 3D point: motion-only problems.

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "evp/slam/camera/pinhole_intrinsics.h"

namespace evp::slam {

/// As ReprojectionCost with the point fixed: parameter blocks [0] quaternion (x, y, z, w) of
/// cam_from_world (use ceres::EigenQuaternionManifold), [1] its translation (3). Same behaviour
/// behind the camera as ReprojectionCost.
class PoseReprojectionCost final : public ceres::SizedCostFunction<2, 4, 3> {
 public:
  PoseReprojectionCost(const PinholeIntrinsics& intrinsics, const Eigen::Vector3d& point_in_world,
                       const Eigen::Vector2d& pixel_px, double sqrt_information)
      : intrinsics_(intrinsics),
        point_in_world_(point_in_world),
        pixel_px_(pixel_px),
        sqrt_information_(sqrt_information) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  PinholeIntrinsics intrinsics_;
  Eigen::Vector3d point_in_world_;
  Eigen::Vector2d pixel_px_;
  double sqrt_information_;
};

}  // namespace evp::slam
