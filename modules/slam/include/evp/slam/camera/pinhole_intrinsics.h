#pragma once
/// Pinhole intrinsics on undistorted pixel coordinates: what every geometric step after frame
/// construction (initialisation, PnP, BA, projection search) uses, as in ORB-SLAM2.

#include <Eigen/Core>

namespace evp::slam {

/// Ideal pinhole camera: u = fx * x / z + cx, v = fy * y / z + cy (x, y, z in the camera frame:
/// x right, y down, z forward, metres or any unit; u, v in undistorted pixels). A plain value.
struct PinholeIntrinsics {
  double fx = 0.0;  ///< focal length along x, px
  double fy = 0.0;  ///< focal length along y, px
  double cx = 0.0;  ///< principal point x, px
  double cy = 0.0;  ///< principal point y, px

  /// Projects `point_in_cam` (z must be non-zero; the caller checks z > 0) to pixels.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_cam) const {
    const double inv_z = 1.0 / point_in_cam.z();
    return {fx * point_in_cam.x() * inv_z + cx, fy * point_in_cam.y() * inv_z + cy};
  }

  /// Templated projection for Ceres cost functors (autodiff or numeric checks).
  template <class T>
  void Project(const T* point_in_cam, T* pixel) const {
    const T inv_z = T(1.0) / point_in_cam[2];
    pixel[0] = T(fx) * point_in_cam[0] * inv_z + T(cx);
    pixel[1] = T(fy) * point_in_cam[1] * inv_z + T(cy);
  }

  /// d(pixel)/d(point_in_cam), 2x3, at `point_in_cam` (z non-zero).
  Eigen::Matrix<double, 2, 3> ProjectJacobian(const Eigen::Vector3d& point_in_cam) const {
    const double inv_z = 1.0 / point_in_cam.z();
    const double inv_z2 = inv_z * inv_z;
    Eigen::Matrix<double, 2, 3> j;
    j << fx * inv_z, 0.0, -fx * point_in_cam.x() * inv_z2,  //
        0.0, fy * inv_z, -fy * point_in_cam.y() * inv_z2;
    return j;
  }

  /// The ray through undistorted pixel `pixel`, scaled to z = 1: (x/z, y/z, 1).
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const {
    return {(pixel.x() - cx) / fx, (pixel.y() - cy) / fy, 1.0};
  }

  /// The 3x3 calibration matrix K.
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
    return k;
  }
};

}  // namespace evp::slam
