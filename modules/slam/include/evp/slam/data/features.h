#pragma once
/// The features of one image: undistorted keypoints, descriptors, pyramid scales, intrinsics and
/// a grid for area queries. Built once per image and immutable afterwards, so frames, keyframes
/// and threads share it through FeaturesPtr (shared_ptr<const Features>).

#include <opencv2/core.hpp>

#include <memory>
#include <vector>

#include "evp/slam/camera/camera_model.h"
#include "evp/slam/camera/pinhole_intrinsics.h"
#include "evp/slam/feature/feature_grid.h"
#include "evp/slam/feature/scale_levels.h"
#include "evp/slam/match/feature_view.h"

namespace evp::slam {

/// Undistorted keypoints of one image with descriptors and an area-query grid.
class Features {
 public:
  /// `keypoints` in undistorted pixels (octave = pyramid level), `descriptors` N x 32 CV_8U,
  /// `bounds` the undistorted image bounds (the grid covers them).
  Features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors, ScaleLevels scales,
           PinholeIntrinsics intrinsics, ImageBounds bounds);

  /// Keypoint indices within the square window of half-side `radius_px` around (x, y), with
  /// octave in [min_level, max_level] (negative = unbounded).
  std::vector<std::size_t> InArea(double x, double y, double radius_px, int min_level = -1,
                                  int max_level = -1) const {
    return grid_.GetFeaturesInArea(x, y, radius_px, min_level, max_level);
  }
  /// The view the matchers take.
  FeatureView view() const { return FeatureView(keypoints_, descriptors_, &grid_); }

  int size() const { return static_cast<int>(keypoints_.size()); }
  const std::vector<cv::KeyPoint>& keypoints() const { return keypoints_; }
  const cv::KeyPoint& keypoint(int i) const { return keypoints_[i]; }
  const cv::Mat& descriptors() const { return descriptors_; }
  const uint8_t* descriptor(int i) const { return descriptors_.ptr<uint8_t>(i); }
  const ScaleLevels& scales() const { return scales_; }
  const PinholeIntrinsics& intrinsics() const { return intrinsics_; }
  const ImageBounds& bounds() const { return bounds_; }
  const FeatureGrid& grid() const { return grid_; }

 private:
  std::vector<cv::KeyPoint> keypoints_;
  cv::Mat descriptors_;
  ScaleLevels scales_;
  PinholeIntrinsics intrinsics_;
  ImageBounds bounds_;
  FeatureGrid grid_;
};

using FeaturesPtr = std::shared_ptr<const Features>;

}  // namespace evp::slam
