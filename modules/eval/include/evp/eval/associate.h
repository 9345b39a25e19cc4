#pragma once
/// Timestamp association of two trajectories, as the TUM benchmark's associate.py does it.

#include <cstddef>
#include <utility>
#include <vector>

#include "evp/eval/trajectory.h"

namespace evp::eval {

/// A matched pair: index into the ground truth and into the estimate.
struct PosePair {
  std::size_t gt = 0;
  std::size_t est = 0;
};

/// Nearest-timestamp, one-to-one association: every (gt, est) candidate with
/// |t_gt - (t_est + offset_s)| <= max_dt_s, taken greedily from the smallest difference, each pose
/// used at most once. Pairs are returned in estimate time order.
/// Throws EvalError (naming both time ranges) if the trajectories do not overlap in time or no
/// pair is found.
std::vector<PosePair> Associate(const Trajectory& gt, const Trajectory& est, double max_dt_s,
                                double offset_s = 0.0);

}  // namespace evp::eval
