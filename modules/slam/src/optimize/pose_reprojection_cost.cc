#include "evp/slam/optimize/pose_reprojection_cost.h"

#include "evp/slam/optimize/reprojection_cost.h"

namespace evp::slam {

bool PoseReprojectionCost::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  return EvaluateReprojection(intrinsics_, pixel_px_, sqrt_information_, parameters[0],
                              parameters[1], point_in_world_.data(), residuals,
                              jacobians ? jacobians[0] : nullptr,
                              jacobians ? jacobians[1] : nullptr, nullptr, false);
}

}  // namespace evp::slam
