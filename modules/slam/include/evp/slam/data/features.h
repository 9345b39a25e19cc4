#pragma once
/// The features of one image: undistorted keypoints, descriptors, pyramid scales and a grid for
/// area queries. Built once per image and immutable afterwards, so frames, keyframes and
/// threads share it through shared_ptr<const Features>.

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <memory>
#include <vector>

namespace evp::slam {

/// Pinhole intrinsics of the undistorted image, pixels.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  /// Projects a camera-frame point (z > 0) to pixels.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const {
    return {fx * p_cam.x() / p_cam.z() + cx, fy * p_cam.y() / p_cam.z() + cy};
  }
  /// The ray (z = 1) through a pixel.
  Eigen::Vector3d Unproject(double u, double v) const {
    return {(u - cx) / fx, (v - cy) / fy, 1.0};
  }
};

/// Scale of each ORB pyramid level (level 0 = 1).
struct PyramidScales {
  float scale_factor = 1.2f;
  std::vector<float> scale;        ///< scale of level l (scale_factor^l)
  std::vector<float> sigma2;       ///< scale^2: variance factor of a keypoint's position
  std::vector<float> inv_sigma2;   ///< 1 / sigma2
  int levels() const { return static_cast<int>(scale.size()); }
  /// Scales for `levels` levels of `factor`.
  static PyramidScales Make(int levels, float factor);
};

/// Undistorted keypoints of one image with descriptors and an area-query grid.
class Features {
 public:
  /// `keypoints` are undistorted pixel positions (octave = pyramid level), `descriptors` N x 32
  /// CV_8U; the grid covers the undistorted image bounds [min_x, max_x) x [min_y, max_y).
  Features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors, PyramidScales scales,
           Intrinsics intrinsics, double min_x, double min_y, double max_x, double max_y);

  /// Keypoint indices within `radius_px` (square window, as ORB-SLAM) of (x, y), with octave
  /// in [min_level, max_level] (max_level < 0 = any).
  std::vector<int> InArea(double x, double y, double radius_px, int min_level = 0,
                          int max_level = -1) const;
  /// True if (x, y) lies inside the image bounds.
  bool InBounds(double x, double y) const {
    return x >= min_x_ && x < max_x_ && y >= min_y_ && y < max_y_;
  }

  int size() const { return static_cast<int>(keypoints_.size()); }
  const std::vector<cv::KeyPoint>& keypoints() const { return keypoints_; }
  const cv::KeyPoint& keypoint(int i) const { return keypoints_[i]; }
  const cv::Mat& descriptors() const { return descriptors_; }
  const uint8_t* descriptor(int i) const { return descriptors_.ptr<uint8_t>(i); }
  const PyramidScales& scales() const { return scales_; }
  const Intrinsics& intrinsics() const { return intrinsics_; }
  double min_x() const { return min_x_; }
  double min_y() const { return min_y_; }
  double max_x() const { return max_x_; }
  double max_y() const { return max_y_; }

 private:
  static constexpr int kCols = 64;
  static constexpr int kRows = 48;
  std::vector<cv::KeyPoint> keypoints_;
  cv::Mat descriptors_;
  PyramidScales scales_;
  Intrinsics intrinsics_;
  double min_x_, min_y_, max_x_, max_y_;
  double cell_w_inv_, cell_h_inv_;
  std::vector<std::vector<int>> cells_;
};

using FeaturesPtr = std::shared_ptr<const Features>;

/// Hamming distance of two 32-byte ORB descriptors.
int DescriptorDistance(const uint8_t* a, const uint8_t* b);

}  // namespace evp::slam
