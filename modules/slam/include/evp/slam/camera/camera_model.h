#pragma once
/// The camera model interface of the SLAM core. Keypoints are undistorted once when a frame is
/// built (UndistortKeyPoints); all later geometry uses `intrinsics()` on undistorted pixels.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "evp/slam/camera/pinhole_intrinsics.h"

namespace evp::slam {

/// Axis-aligned bounds of the undistorted image, in undistorted pixels (ORB-SLAM's
/// mnMinX..mnMaxY). Used to size the feature grid and to reject projections.
struct ImageBounds {
  double min_x = 0.0;  ///< px
  double max_x = 0.0;  ///< px
  double min_y = 0.0;  ///< px
  double max_y = 0.0;  ///< px
  double width() const { return max_x - min_x; }
  double height() const { return max_y - min_y; }
  /// True if (x, y) lies inside [min_x, max_x) x [min_y, max_y).
  bool Contains(double x, double y) const {
    return x >= min_x && x < max_x && y >= min_y && y < max_y;
  }
};

/// A calibrated camera: maps points in the camera frame (x right, y down, z forward) to the
/// pixels of the raw (distorted) image and back. Immutable after construction, so any thread
/// may call it concurrently.
class CameraModel {
 public:
  virtual ~CameraModel() = default;

  /// Image width, px.
  virtual int width() const = 0;
  /// Image height, px.
  virtual int height() const = 0;
  /// Model name for messages ("pinhole_radtan").
  virtual std::string name() const = 0;

  /// Projects `point_in_cam` to raw (distorted) pixel coordinates. Returns false (pixel
  /// untouched) if the point is not in front of the camera (z <= 0). The pixel may lie
  /// outside the image; the caller checks bounds.
  virtual bool Project(const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* pixel) const = 0;

  /// The ray through raw pixel `pixel` as (x/z, y/z, 1) in the camera frame.
  virtual Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const = 0;

  /// Maps raw pixel coordinates to undistorted pixel coordinates of `intrinsics()`.
  /// `undistorted` is resized to `distorted.size()`; may be the same vector as `distorted`.
  virtual void UndistortPoints(const std::vector<cv::Point2f>& distorted,
                               std::vector<cv::Point2f>* undistorted) const = 0;

  /// Pinhole intrinsics that apply to undistorted pixel coordinates.
  virtual PinholeIntrinsics intrinsics() const = 0;

  /// Bounds of the undistorted image (ORB-SLAM: the undistorted image corners; without
  /// distortion exactly [0, width) x [0, height)).
  virtual ImageBounds undistorted_bounds() const = 0;

  /// True if the model has non-zero distortion.
  virtual bool has_distortion() const = 0;

  /// Copies `keypoints` into `undistorted` with pt replaced by its undistorted position (size,
  /// angle, response, octave kept). `undistorted` may not alias `keypoints`.
  void UndistortKeyPoints(const std::vector<cv::KeyPoint>& keypoints,
                          std::vector<cv::KeyPoint>* undistorted) const;
};

}  // namespace evp::slam
