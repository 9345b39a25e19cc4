#pragma once
/// Pinhole camera with radial-tangential (OpenCV / ORB-SLAM "radtan") distortion: the intrinsics
/// the renderer images with and the dataset's camera.yaml holds.

#include <Eigen/Core>

namespace evp::render {

/// Intrinsics of a pinhole camera with radial-tangential distortion (k1, k2, p1, p2, k3, as
/// OpenCV defines them). Pixel coordinates: origin at the centre of the top-left pixel, x right,
/// y down. Camera frame: x right, y down, z along the optical axis.
struct CameraIntrinsics {
  int width = 640;    ///< image width, px
  int height = 380;   ///< image height, px
  double fx = 420.0;  ///< focal length x, px (640 px wide -> about 75 deg horizontal field of view)
  double fy = 420.0;  ///< focal length y, px
  double cx = 319.5;  ///< principal point x, px
  double cy = 189.5;  ///< principal point y, px
  double k1 = 0.0;    ///< radial distortion r^2
  double k2 = 0.0;    ///< radial distortion r^4
  double p1 = 0.0;    ///< tangential distortion
  double p2 = 0.0;    ///< tangential distortion
  double k3 = 0.0;    ///< radial distortion r^6

  template <class V>
  void Fields(V& v) {
    v("width", width, "px");
    v("height", height, "px");
    v("fx", fx, "px");
    v("fy", fy, "px");
    v("cx", cx, "px");
    v("cy", cy, "px");
    v("k1", k1, "");
    v("k2", k2, "");
    v("p1", p1, "");
    v("p2", p2, "");
    v("k3", k3, "");
  }
  /// Throws ConfigError for a non-positive size or focal length, a principal point outside the
  /// image, or non-finite coefficients.
  void Check() const;

  /// True if any distortion coefficient is non-zero.
  bool HasDistortion() const;

  /// Applies the distortion to undistorted normalized coordinates (x/z, y/z).
  Eigen::Vector2d Distort(const Eigen::Vector2d& undistorted) const;

  /// Projects a point in the camera frame to (distorted) pixel coordinates. False (and `px`
  /// untouched) if the point is not in front of the camera (z <= 0).
  bool Project(const Eigen::Vector3d& point_in_camera, Eigen::Vector2d* px) const;
};

}  // namespace evp::render
