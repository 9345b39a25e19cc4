#pragma once
/// ORB feature extraction as in ORB-SLAM2: scale pyramid, FAST per cell with an initial and a
/// minimum threshold, per-level quadtree distribution to a geometric quota, intensity-centroid
/// orientation, rotated BRIEF (256 bits) on a Gaussian-blurred level image.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "evp/slam/feature/orb_options.h"
#include "evp/slam/feature/scale_levels.h"

namespace evp::slam {

/// Size of one ORB descriptor, bytes (256 bits).
inline constexpr int kOrbDescriptorBytes = 32;

/// Extracts ORB keypoints and descriptors from 8-bit grey images. Deterministic: the same
/// image and options always give the same output. Holds reusable buffers, so one instance
/// must be used by one thread at a time (make one extractor per thread).
class OrbExtractor {
 public:
  /// Calls options.Check() (throws evp::ConfigError on invalid options).
  explicit OrbExtractor(const OrbOptions& options);

  /// Extracts features from `gray` (CV_8UC1, any stride, at least min_image_size() in each
  /// dimension). On success returns true and fills `keypoints` and `descriptors`:
  /// - keypoints: level-0 pixel coordinates of the raw (distorted) image; octave = pyramid
  ///   level; angle in degrees [0, 360); size = patch_size * scale; response = FAST score.
  ///   Ordered by level, then by quadtree node. A level-l pixel maps to level 0 pixel-centre
  ///   aligned, as cv::resize samples: x_0 = (x_l + 0.5) * w_0 / w_l - 0.5 (same for y), with
  ///   w_l = round(w_0 / s^l) the width of level l.
  /// - descriptors: keypoints.size() x 32, CV_8U; row i describes keypoints[i].
  /// On bad input (empty, wrong type or too small) returns false, clears the outputs and
  /// writes the reason to `error` if given; never throws or aborts for bad images.
  bool Extract(const cv::Mat& gray, std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors,
               std::string* error = nullptr);

  /// Smallest accepted image side, px (2 * edge_threshold + 1).
  int min_image_size() const;

  const OrbOptions& options() const { return options_; }
  /// Scale tables of the pyramid (scale, inverse, sigma^2 per level).
  const ScaleLevels& scale_levels() const { return scales_; }
  int num_levels() const { return options_.num_levels; }
  const std::vector<float>& scale_factors() const { return scales_.scale; }
  const std::vector<float>& inv_scale_factors() const { return scales_.inv_scale; }
  const std::vector<float>& level_sigma2() const { return scales_.sigma2; }
  const std::vector<float>& inv_level_sigma2() const { return scales_.inv_sigma2; }
  /// Features requested per level (sums to num_features).
  const std::vector<int>& features_per_level() const { return features_per_level_; }
  /// The pyramid of the last successful Extract() (level l is the image resized by 1/s^l).
  const std::vector<cv::Mat>& pyramid() const { return pyramid_; }

 private:
  void BuildPyramid(const cv::Mat& gray);
  // Detects, distributes and orients the keypoints of one level (level pixel coordinates).
  void DetectLevel(int level, std::vector<cv::KeyPoint>* keypoints);
  // Writes the descriptors of `keypoints` (level coordinates) of `level` to rows of `out`.
  void DescribeLevel(int level, const std::vector<cv::KeyPoint>& keypoints, cv::Mat* out);

  OrbOptions options_;
  ScaleLevels scales_;
  std::vector<int> features_per_level_;
  std::vector<int> umax_;             // half-width of the circular patch per row offset
  std::vector<cv::Point2f> pattern_;  // BRIEF test points, pairs (2i, 2i + 1)
  int pattern_pad_ = 0;               // border added before blurring (0: not needed), px
  std::vector<cv::Mat> pyramid_;
  std::vector<cv::Mat> padded_;   // per level, reused between calls
  std::vector<cv::Mat> blurred_;  // per level, reused between calls
  std::vector<cv::KeyPoint> candidates_;
  std::vector<cv::KeyPoint> cell_candidates_;
};

}  // namespace evp::slam
