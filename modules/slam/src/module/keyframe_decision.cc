#include "evp/slam/module/keyframe_decision.h"

namespace evp::slam {

KeyFrameAction DecideKeyFrame(const KeyFrameDecisionInput& in, const KeyFrameDecisionOptions& o) {
  // Shortly after a relocalization the map is trusted less: wait, unless the map is tiny.
  if (in.frames_since_relocalization < o.max_frames && in.num_keyframes > o.max_frames) {
    return KeyFrameAction::kNone;
  }
  const bool due = in.frames_since_keyframe >= o.max_frames;
  const bool moved = in.baseline_depth_ratio >= o.min_baseline_depth_ratio;
  const bool collapsing = in.tracked_inliers < o.collapse_ratio * in.reference_points;
  const bool idle_and_allowed =
      in.frames_since_keyframe >= o.min_frames && in.mapping_idle && (moved || collapsing);
  const bool weak = in.tracked_inliers < o.reference_ratio * in.reference_points &&
                    in.tracked_inliers > o.min_inliers;
  if (!((due || idle_and_allowed) && weak)) return KeyFrameAction::kNone;
  // Monocular: only hand a keyframe to an idle mapper; a busy one is asked to finish early
  // (ORB-SLAM2 interrupts the BA only when c1a, "max frames passed", holds).
  return in.mapping_idle ? KeyFrameAction::kInsert : KeyFrameAction::kInterruptMapping;
}

bool ShouldInsertKeyFrame(const KeyFrameDecisionInput& in, const KeyFrameDecisionOptions& o) {
  return DecideKeyFrame(in, o) == KeyFrameAction::kInsert;
}

}  // namespace evp::slam
