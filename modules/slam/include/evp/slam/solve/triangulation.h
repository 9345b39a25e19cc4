#pragma once
/// Linear two-view triangulation and the checks local mapping and initialisation apply to a new
/// point: positive depth in both views, reprojection error, parallax.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>

#include "evp/common/options.h"
#include "evp/slam/camera/pinhole_intrinsics.h"

namespace evp::slam {

/// The point X (inhomogeneous, in the frame both projection matrices map from) minimizing the
/// algebraic error of x1 ~ P1 X, x2 ~ P2 X (DLT, SVD of the 4x4 system). `x1`, `x2` are image
/// points in the units of P (pixels if P = K [R|t], normalized coordinates if P = [R|t]).
/// nullopt if the solution is at infinity or not finite. Pure.
std::optional<Eigen::Vector3d> TriangulateLinear(const Eigen::Matrix<double, 3, 4>& p1,
                                                 const Eigen::Matrix<double, 3, 4>& p2,
                                                 const Eigen::Vector2d& x1,
                                                 const Eigen::Vector2d& x2);

/// Checks of TriangulateChecked.
struct TriangulationOptions {
  double reprojection_chi2 = 5.991;  ///< max |reprojection error|^2 / sigma^2 per view, chi2
  double max_cos_parallax = 0.9998;  ///< reject rays closer than this cosine (~1.1 deg), cosine

  template <class V>
  void Fields(V& v) {
    v("reprojection_chi2", reprojection_chi2, "chi2");
    v("max_cos_parallax", max_cos_parallax, "cosine");
  }
  void Check() const {
    EVP_CONFIG_CHECK(reprojection_chi2 > 0, "reprojection_chi2 must be > 0");
    EVP_CONFIG_CHECK(max_cos_parallax > 0 && max_cos_parallax <= 1,
                     "max_cos_parallax must be in (0, 1]");
  }
};

/// One view of a point to triangulate.
struct TriangulationView {
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< undistorted pixel, px
  double sigma_px = 1.0;                            ///< position std-dev (ORB level scale), px
};

/// A triangulated point that passed the checks.
struct TriangulatedPoint {
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  double cos_parallax = 1.0;  ///< cosine of the angle between the two rays at the point
};

/// Triangulates a point seen in two views and checks it (ORB-SLAM's local mapping): ray
/// parallax cosine < max_cos_parallax, depth > 0 in both, chi2 in each view < reprojection_chi2.
/// nullopt if any check fails or the input is not finite. Pure, any thread.
std::optional<TriangulatedPoint> TriangulateChecked(const TriangulationOptions& options,
                                                    const TriangulationView& view1,
                                                    const TriangulationView& view2);

}  // namespace evp::slam
