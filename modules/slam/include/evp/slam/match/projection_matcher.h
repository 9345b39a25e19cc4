#pragma once
/// Search by projection: points with known predicted positions in a frame (local map points,
/// the last frame's points through the motion model, map points to fuse into a keyframe) are
/// matched to the frame's keypoints near their prediction.

#include <opencv2/core.hpp>
#include <vector>

#include "evp/slam/feature/scale_levels.h"
#include "evp/slam/match/feature_view.h"
#include "evp/slam/match/matcher_options.h"

namespace evp::slam {

/// One point to look for in the target frame. The geometric tests (in front of the camera,
/// inside the bounds, in the scale-invariance distance range, viewing angle) are the caller's.
struct ProjectionQuery {
  float u_px = 0.0f;       ///< predicted undistorted x in the target frame, px
  float v_px = 0.0f;       ///< predicted undistorted y in the target frame, px
  float radius_px = 0.0f;  ///< half-side of the square search window, px (already scaled)
  int min_level = -1;      ///< lowest pyramid level searched, inclusive (< 0: none)
  int max_level = -1;      ///< highest pyramid level searched, inclusive (< 0: none)
  float ref_angle_deg =
      -1.0f;  ///< angle of the reference keypoint for the rotation check (< 0: none)
};

/// Builds a local-map query (ORB-SLAM Tracking::SearchLocalPoints): radius = th *
/// (view_cos > view_cos_narrow ? radius_narrow_px : radius_wide_px) * scale[predicted_level]
/// with th = options.local_map_radius_th * radius_multiplier (ORB-SLAM uses 3 right after a
/// relocalisation), levels [predicted_level - 1, predicted_level].
ProjectionQuery MakeLocalMapQuery(const MatcherOptions& options, const ScaleLevels& scales,
                                  float u_px, float v_px, int predicted_level, float view_cos,
                                  float radius_multiplier = 1.0f);

/// Builds a motion-model query (ORB-SLAM SearchByProjection(CurrentFrame, LastFrame)): radius
/// = last_frame_radius_px * radius_multiplier * scale[last_level] (ORB-SLAM retries with
/// multiplier 2 when too few matches), levels [last_level - 1, last_level + 1], reference
/// angle = the last frame keypoint's angle.
ProjectionQuery MakeLastFrameQuery(const MatcherOptions& options, const ScaleLevels& scales,
                                   float u_px, float v_px, int last_level, float last_angle_deg,
                                   float radius_multiplier = 1.0f);

/// Builds a fuse query (ORB-SLAM ORBmatcher::Fuse): radius = fuse_radius_px * scale[level],
/// levels [predicted_level - 1, predicted_level].
ProjectionQuery MakeFuseQuery(const MatcherOptions& options, const ScaleLevels& scales, float u_px,
                              float v_px, int predicted_level);

/// Local-map search. Query i uses row i of `query_descriptors` (queries.size() x 32).
/// Candidates are frame keypoints in the window and level range with taken[idx] false
/// (`taken` may be null, else frame.size() long: keypoints already matched to a map point);
/// the best must be <= th_high and, if the second best is on the same level, < local_map_ratio
/// * second. A frame keypoint claimed by several queries goes to the closest descriptor.
/// `matches` gets one frame index or -1 per query; returns the count. Needs frame.grid.
int SearchByProjection(const MatcherOptions& options, const std::vector<ProjectionQuery>& queries,
                       const cv::Mat& query_descriptors, const FeatureView& frame,
                       const std::vector<bool>* taken, std::vector<int>* matches);

/// Motion-model search (constant velocity, last frame -> current frame). Same primitive with
/// the last-frame radius: best <= th_high, no ratio test, unique frame keypoints (closest
/// wins), rotation histogram over (ref_angle_deg, frame angle) if last_frame_check_orientation.
int SearchByProjectionFromLastFrame(const MatcherOptions& options,
                                    const std::vector<ProjectionQuery>& queries,
                                    const cv::Mat& query_descriptors, const FeatureView& frame,
                                    const std::vector<bool>* taken, std::vector<int>* matches);

/// Fuse search into a keyframe: candidates in the window and level range whose reprojection
/// error e^2 = (u - x)^2 + (v - y)^2 satisfies e^2 * inv_sigma2[level] < fuse_chi2; best
/// distance <= th_low. Several queries may return the same keyframe index (the caller fuses).
int SearchForFuse(const MatcherOptions& options, const ScaleLevels& scales,
                  const std::vector<ProjectionQuery>& queries, const cv::Mat& query_descriptors,
                  const FeatureView& keyframe, std::vector<int>* matches);

}  // namespace evp::slam
