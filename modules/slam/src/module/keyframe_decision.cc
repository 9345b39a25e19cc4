#include "evp/slam/module/keyframe_decision.h"

namespace evp::slam {

bool ShouldInsertKeyFrame(const KeyFrameDecisionInput& in, const KeyFrameDecisionOptions& o) {
  // Shortly after a relocalization the map is trusted less: wait, unless the map is tiny.
  if (in.frames_since_relocalization < o.max_frames && in.num_keyframes > o.max_frames) {
    return false;
  }
  const bool due = in.frames_since_keyframe >= o.max_frames;
  const bool idle_and_allowed = in.frames_since_keyframe >= o.min_frames && in.mapping_idle;
  const bool weak = in.tracked_inliers < o.reference_ratio * in.reference_points &&
                    in.tracked_inliers > o.min_inliers;
  if (!((due || idle_and_allowed) && weak)) return false;
  // Monocular: only hand a keyframe to an idle mapper (it gets interrupted otherwise).
  return in.mapping_idle;
}

}  // namespace evp::slam
