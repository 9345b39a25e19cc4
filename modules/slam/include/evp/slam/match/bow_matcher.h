#pragma once
/// Descriptor matching restricted by the vocabulary's direct index (ORB-SLAM2's SearchByBoW):
/// features are compared only with features under the same vocabulary node.

#include <vector>

#include "evp/slam/match/feature_view.h"
#include "evp/slam/match/matcher_options.h"
#include "evp/slam/place/bow_vector.h"

namespace evp::slam {

/// For every feature i of `a` with a_mask[i] (all if empty), the nearest feature of `b` under
/// the same node: best <= th_low and best < ratio * second best; each b feature used once
/// (closest wins); rotation histogram over keypoint angles if `check_orientation`. `matches`
/// gets one b index or -1 per a feature; returns the count. Pure.
int SearchByBoW(const MatcherOptions& options, double ratio, bool check_orientation,
                const FeatureView& a, const FeatureVector& a_nodes,
                const std::vector<bool>& a_mask, const FeatureView& b,
                const FeatureVector& b_nodes, std::vector<int>* matches);

}  // namespace evp::slam
