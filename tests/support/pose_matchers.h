#pragma once
/// gtest helpers comparing poses with separate rotation and translation tolerances.

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace evp::test {

/// Angle of the rotation a^-1 b, rad.
inline double RotationDistanceRad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

/// Success when the rotations differ by <= rot_tol_rad and translations by <= trans_tol_m.
inline ::testing::AssertionResult PoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                           double rot_tol_rad, double trans_tol_m) {
  const double dr = RotationDistanceRad(a.linear(), b.linear());
  const double dt = (a.translation() - b.translation()).norm();
  if (std::isfinite(dr) && std::isfinite(dt) && dr <= rot_tol_rad && dt <= trans_tol_m) {
    return ::testing::AssertionSuccess();
  }
  std::ostringstream os;
  os << "poses differ: rotation " << dr << " rad (tol " << rot_tol_rad << "), translation " << dt
     << " m (tol " << trans_tol_m << ")\n  a.t = " << a.translation().transpose()
     << "\n  b.t = " << b.translation().transpose();
  return ::testing::AssertionFailure() << os.str();
}

/// EXPECT that poses a and b are near (see PoseNear).
inline void ExpectPoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                           double rot_tol_rad, double trans_tol_m) {
  EXPECT_TRUE(PoseNear(a, b, rot_tol_rad, trans_tol_m));
}

}  // namespace evp::test
