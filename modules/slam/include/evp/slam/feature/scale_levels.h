#pragma once
/// Scale factors of an image pyramid and the per-level quantities ORB-SLAM derives from them.

#include <vector>

namespace evp::slam {

/// Per-level scale data of a pyramid with `num_levels` levels and ratio `scale_factor`:
/// level l has scale s^l (level-0 pixels per level-l pixel). A plain value; copy freely.
struct ScaleLevels {
  int num_levels = 1;
  double scale_factor = 1.0;
  double log_scale_factor = 0.0;  ///< log(scale_factor)
  std::vector<float> scale;       ///< s^l
  std::vector<float> inv_scale;   ///< 1 / s^l
  std::vector<float> sigma2;      ///< (s^l)^2: keypoint position variance at level l, px^2
  std::vector<float> inv_sigma2;  ///< 1 / sigma2

  /// Builds the tables; scale_factor must be >= 1 and num_levels >= 1 (else aborts).
  static ScaleLevels Make(int num_levels, double scale_factor);

  /// ORB-SLAM's MapPoint::PredictScale: the level at which a point whose scale-invariance
  /// upper distance is `max_distance` (ORB-SLAM's mfMaxDistance, same unit as `distance`) is
  /// expected when seen from `distance`; clamped to [0, num_levels - 1].
  int PredictLevel(double distance, double max_distance) const;
};

}  // namespace evp::slam
