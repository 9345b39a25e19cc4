#pragma once
/// When the tracker makes a new keyframe (ORB-SLAM2's NeedNewKeyFrame, monocular case).

#include <cstdint>
#include <limits>

#include "evp/common/options.h"

namespace evp::slam {

/// Thresholds of the keyframe decision.
struct KeyFrameDecisionOptions {
  /// Frames since the last keyframe before one may be made when mapping is idle. ORB-SLAM uses
  /// 0; in sync mode (mapping always idle) that makes nearly every frame a keyframe. KITTI 07
  /// (tests/slam/kitti_test.cc), ATE % of distance sync / async: 0 -> 0.32 / 0.37,
  /// 2 -> 0.34 / 0.30, 3 -> 0.39 / 0.36.
  int min_frames = 2;
  int max_frames = 10;             ///< frames since the last keyframe after which one is due (about the frame rate)
  double reference_ratio = 0.9;    ///< make one if tracked inliers < ratio * points of the reference keyframe
  int min_inliers = 15;            ///< never from a frame tracking fewer inliers than this
  int min_observations = 3;        ///< count reference points seen by at least this many keyframes (2 while the map has <= 2 keyframes)
  /// Before max_frames, a keyframe also needs the camera to have moved this fraction of the
  /// median scene depth since the last keyframe (PTAM's rule): 0.02 of the depth is the
  /// baseline a new point needs to pass the triangulation parallax check (about 1.1 degrees).
  /// Without it a slow camera at 30 fps with an idle mapper makes a keyframe every min_frames
  /// frames and culls most again. 0 = off (ORB-SLAM2), the default: measured on the rendered
  /// flights in sync mode (evp-slam-run, with the former whole-map scale-drift correction and
  /// world.drift_min_error 0.01), ATE RMSE off / 0.02:
  /// paved square 0.115 / 0.089 m, football field 0.048 / 0.065 m, crop rows 0.036 / 0.106 m,
  /// with 669 / 263, 1078 / 515 and 447 / 313 keyframes made (and 2-3x less mapping time);
  /// at its default then, world.drift_min_error 0.03: 0.119 / 0.120, 0.177 / 0.279, 0.162 / 0.292 m.
  double min_baseline_depth_ratio = 0.0;
  /// Tracking below this fraction of the reference points makes a keyframe whatever the baseline
  /// (rotation in place, the scene leaving the view).
  double collapse_ratio = 0.5;

  template <class V>
  void Fields(V& v) {
    v("min_frames", min_frames, "frames");
    v("max_frames", max_frames, "frames");
    v("reference_ratio", reference_ratio, "");
    v("min_inliers", min_inliers, "matches");
    v("min_observations", min_observations, "keyframes");
    v("min_baseline_depth_ratio", min_baseline_depth_ratio, "baseline / median depth");
    v("collapse_ratio", collapse_ratio, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(min_frames >= 0 && max_frames >= min_frames, "keyframe: 0 <= min_frames <= max_frames");
    EVP_CONFIG_CHECK(reference_ratio > 0 && reference_ratio <= 1, "keyframe.reference_ratio in (0, 1]");
    EVP_CONFIG_CHECK(min_inliers >= 0, "keyframe.min_inliers >= 0");
    EVP_CONFIG_CHECK(min_observations >= 1, "keyframe.min_observations >= 1");
    EVP_CONFIG_CHECK(min_baseline_depth_ratio >= 0 && min_baseline_depth_ratio < 1,
                     "keyframe.min_baseline_depth_ratio in [0, 1)");
    EVP_CONFIG_CHECK(collapse_ratio >= 0 && collapse_ratio <= reference_ratio,
                     "keyframe: 0 <= collapse_ratio <= reference_ratio");
  }
};

/// What the decision looks at.
struct KeyFrameDecisionInput {
  int64_t frames_since_keyframe = 0;
  int64_t frames_since_relocalization = 1 << 30;
  int num_keyframes = 0;
  bool mapping_idle = true;       ///< the local mapper accepts a keyframe now
  int tracked_inliers = 0;        ///< map points matched (inliers) in the current frame
  int reference_points = 0;       ///< points of the reference keyframe with >= min_observations
  /// Distance from the last keyframe's centre / median depth of the tracked points; infinity
  /// when unknown (no last keyframe, no depths).
  double baseline_depth_ratio = std::numeric_limits<double>::infinity();
};

/// What the tracker does about a keyframe after tracking a frame.
enum class KeyFrameAction {
  kNone,              ///< no keyframe wanted (or not yet)
  kInsert,            ///< make the frame a keyframe (the mapper is idle)
  kInterruptMapping,  ///< one is overdue but the mapper is busy: cut its bundle adjustment short
};

/// The keyframe decision (ORB-SLAM2's NeedNewKeyFrame, monocular). A busy mapper is only
/// interrupted when a keyframe is due by max_frames, not merely allowed by min_frames: the
/// local bundle adjustment of the keyframe before must get the time to run.
KeyFrameAction DecideKeyFrame(const KeyFrameDecisionInput& in, const KeyFrameDecisionOptions& o);

/// True if the current frame should become a keyframe (DecideKeyFrame() == kInsert).
bool ShouldInsertKeyFrame(const KeyFrameDecisionInput& in, const KeyFrameDecisionOptions& o);

/// The min_observations to use for a map of `num_keyframes` keyframes.
inline int KeyFrameMinObservations(int num_keyframes, const KeyFrameDecisionOptions& o) {
  return num_keyframes <= 2 ? (o.min_observations < 2 ? o.min_observations : 2) : o.min_observations;
}

}  // namespace evp::slam
