#pragma once
/// Pinhole camera with radial-tangential (Brown-Conrady) distortion, OpenCV's order and formula:
///   x' = x/z, y' = y/z, r2 = x'^2 + y'^2, radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
///   xd = x' radial + 2 p1 x'y' + p2 (r2 + 2x'^2),  yd = y' radial + p1 (r2 + 2y'^2) + 2 p2 x'y'
///   u = fx xd + cx, v = fy yd + cy.

#include <Eigen/Core>

#include "evp/slam/camera/camera_model.h"

namespace evp::slam {

/// Distortion coefficients in OpenCV order (k1 k2 p1 p2 k3).
struct RadTanDistortion {
  double k1 = 0.0;
  double k2 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  double k3 = 0.0;
  bool IsZero() const { return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0 && k3 == 0.0; }
};

/// PinholeRadtan: see the file comment. Immutable and thread-safe after construction.
class PinholeRadtan : public CameraModel {
 public:
  /// Iterative undistortion settings (fixed-point inversion of the distortion).
  static constexpr int kUndistortIterations = 20;
  static constexpr double kUndistortTolerance = 1e-10;  ///< normalised units

  /// `width`, `height` in px; `pinhole` the intrinsics; `distortion` the coefficients.
  /// Aborts on a programmer error (non-positive size or focal length); user input goes
  /// through CameraOptions::Check() and MakeCamera().
  PinholeRadtan(int width, int height, const PinholeIntrinsics& pinhole,
                const RadTanDistortion& distortion);

  int width() const override { return width_; }
  int height() const override { return height_; }
  std::string name() const override { return "pinhole_radtan"; }
  bool Project(const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* pixel) const override;
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const override;
  void UndistortPoints(const std::vector<cv::Point2f>& distorted,
                       std::vector<cv::Point2f>* undistorted) const override;
  PinholeIntrinsics intrinsics() const override { return pinhole_; }
  ImageBounds undistorted_bounds() const override { return bounds_; }
  bool has_distortion() const override { return !distortion_.IsZero(); }

  /// Projection with its analytic Jacobian d(pixel)/d(point_in_cam) (2x3, row-major order u, v
  /// by x, y, z). Returns false (outputs untouched) if z <= 0. `jacobian` may be null.
  bool ProjectWithJacobian(const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* pixel,
                           Eigen::Matrix<double, 2, 3>* jacobian) const;

  /// Applies the distortion to normalised coordinates (x/z, y/z).
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;
  /// Inverts Distort() iteratively; returns normalised undistorted coordinates.
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted_normalized) const;

  const RadTanDistortion& distortion() const { return distortion_; }

 private:
  ImageBounds ComputeUndistortedBounds() const;

  int width_;
  int height_;
  PinholeIntrinsics pinhole_;
  RadTanDistortion distortion_;
  ImageBounds bounds_;
};

}  // namespace evp::slam
