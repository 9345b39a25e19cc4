#pragma once
/// The score of a two-view model (homography or fundamental) over a set of matches.

#include <vector>

namespace evp::slam {

/// Result of scoring a two-view model over all matches (ORB-SLAM's symmetric scoring).
struct TwoViewScore {
  double score = 0.0;         ///< sum over matches and directions of (threshold - chi2), unitless
  int num_inliers = 0;        ///< number of matches flagged inlier
  std::vector<bool> inliers;  ///< one flag per match
};

}  // namespace evp::slam
