#pragma once
/// Rotation-consistency check of ORB-SLAM: matches vote with their keypoint angle difference;
/// only the three most voted bins (2nd and 3rd only if comparable to the 1st) survive.

#include <vector>

namespace evp::slam {

/// Histogram of angle differences of matches. Not thread-safe; one per matching call.
class RotationHistogram {
 public:
  /// `bins` >= 1 over 360 degrees; `min_bin_ratio`: the 2nd and 3rd bins are kept only if
  /// they hold at least this fraction of the 1st bin's votes.
  RotationHistogram(int bins, double min_bin_ratio);

  /// Votes for match `id` with keypoint angles `angle1_deg`, `angle2_deg` (any range; angles
  /// < 0, i.e. OpenCV's "not computed", are ignored so the match is kept).
  void Add(float angle1_deg, float angle2_deg, int id);

  /// Ids of matches outside the kept bins (to be removed by the caller).
  std::vector<int> Outliers() const;

  /// Index of the bin a rotation (angle2 - angle1) falls in.
  int BinOf(float angle1_deg, float angle2_deg) const;

 private:
  double min_bin_ratio_;
  std::vector<std::vector<int>> bins_;
};

}  // namespace evp::slam
