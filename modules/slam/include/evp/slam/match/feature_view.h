#pragma once
/// A read-only view of one frame's features, the input of every matcher.

#include <opencv2/core.hpp>
#include <vector>

#include "evp/slam/feature/feature_grid.h"

namespace evp::slam {

/// Non-owning view: the referenced data must outlive the view (use it within one call).
/// `keypoints` are undistorted (pt in undistorted px, octave = level, angle in degrees);
/// `descriptors` has one 32-byte CV_8U row per keypoint; `grid` indexes `keypoints` (required
/// by the searches that look in an area of this frame, may be null otherwise).
struct FeatureView {
  FeatureView(const std::vector<cv::KeyPoint>& keypoints_in, const cv::Mat& descriptors_in,
              const FeatureGrid* grid_in = nullptr)
      : keypoints(keypoints_in), descriptors(descriptors_in), grid(grid_in) {}

  const std::vector<cv::KeyPoint>& keypoints;
  const cv::Mat& descriptors;
  const FeatureGrid* grid;

  int size() const { return static_cast<int>(keypoints.size()); }
};

}  // namespace evp::slam
