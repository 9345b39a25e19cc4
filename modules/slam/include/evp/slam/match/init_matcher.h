#pragma once
/// Matching of the two frames of monocular initialisation (ORB-SLAM's
/// SearchForInitialization).

#include <opencv2/core.hpp>
#include <vector>

#include "evp/slam/match/feature_view.h"
#include "evp/slam/match/matcher_options.h"

namespace evp::slam {

/// Matches level-0 keypoints of `frame1` (the initial frame) to level-0 keypoints of `frame2`
/// (needs frame2.grid) searching a square window of options.init_window_px around
/// (*prev_matched)[i], with max distance th_low, ratio init_ratio, one match per frame2
/// keypoint (the closer one wins) and the rotation histogram if init_check_orientation.
/// `prev_matched` (size frame1.size(); initially frame1's undistorted positions) is updated
/// to the matched positions in frame2, so that successive calls track the initial frame.
/// `matches12` gets, for every keypoint of frame1, the index in frame2 or -1.
/// Returns the number of matches. Pure function of its inputs; any thread.
int MatchForInitialization(const MatcherOptions& options, const FeatureView& frame1,
                           const FeatureView& frame2, std::vector<cv::Point2f>* prev_matched,
                           std::vector<int>* matches12);

}  // namespace evp::slam
