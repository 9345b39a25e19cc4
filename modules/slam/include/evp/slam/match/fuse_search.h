#pragma once
/// The search half of map-point fusion (ORB-SLAM's ORBmatcher::Fuse): project map points into a
/// keyframe, keep those it could observe, and find each one's keypoint. Local mapping and loop
/// closing then merge the matches by their own rules.

#include <vector>

#include "evp/slam/data/map.h"
#include "evp/slam/match/matcher_options.h"

namespace evp::slam {

/// A map point and the keypoint of the target keyframe it matched.
struct FuseMatch {
  MapPointId point;
  int keypoint = -1;
};

/// The points of `points` still in the map (a fused-away or erased one is skipped, as in
/// ORB-SLAM) that keyframe `target` does not observe yet, that are in front of it and inside
/// its image, within 0.8-1.2 times their scale-invariance distance range, and seen within
/// acos(min_view_cos) of their mean viewing direction (-1 = any angle), each matched by
/// SearchForFuse. Reads the map only; empty for an unknown keyframe.
std::vector<FuseMatch> SearchFuseMatches(const Map& map, KeyFrameId target,
                                         const std::vector<MapPointId>& points,
                                         const MatcherOptions& matcher, double min_view_cos);

}  // namespace evp::slam
