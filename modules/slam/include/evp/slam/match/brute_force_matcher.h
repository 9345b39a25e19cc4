#pragma once
/// Brute-force descriptor matching with a ratio test, for relocalisation (in place of ORB-SLAM's
/// bag-of-words SearchByBoW until a vocabulary exists).

#include <vector>

#include "evp/slam/match/feature_view.h"
#include "evp/slam/match/matcher_options.h"

namespace evp::slam {

/// Matches every query row (with query_mask[i], or all if the mask is empty) to its nearest
/// `train` descriptor: best <= th_low and best < brute_force_ratio * second best; each train
/// row used once (closest wins); rotation histogram over keypoint angles if
/// brute_force_check_orientation and both views have keypoints (query.keypoints may be empty
/// to disable it). `matches` gets one train index or -1 per query row; returns the count.
int MatchBruteForce(const MatcherOptions& options, const FeatureView& query,
                    const std::vector<bool>& query_mask, const FeatureView& train,
                    std::vector<int>* matches);

}  // namespace evp::slam
