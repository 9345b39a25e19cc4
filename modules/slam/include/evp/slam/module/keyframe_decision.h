#pragma once
/// When the tracker makes a new keyframe (ORB-SLAM2's NeedNewKeyFrame, monocular case).

#include <cstdint>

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

  template <class V>
  void Fields(V& v) {
    v("min_frames", min_frames, "frames");
    v("max_frames", max_frames, "frames");
    v("reference_ratio", reference_ratio, "");
    v("min_inliers", min_inliers, "matches");
    v("min_observations", min_observations, "keyframes");
  }
  void Check() const {
    EVP_CONFIG_CHECK(min_frames >= 0 && max_frames >= min_frames, "keyframe: 0 <= min_frames <= max_frames");
    EVP_CONFIG_CHECK(reference_ratio > 0 && reference_ratio <= 1, "keyframe.reference_ratio in (0, 1]");
    EVP_CONFIG_CHECK(min_inliers >= 0, "keyframe.min_inliers >= 0");
    EVP_CONFIG_CHECK(min_observations >= 1, "keyframe.min_observations >= 1");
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
