#pragma once
/// Absolute trajectory error (ATE, after Umeyama alignment) and relative pose error (RPE, over a
/// distance as KITTI defines it, or over a time / frame delta as TUM defines it).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "evp/eval/align.h"
#include "evp/eval/trajectory.h"

namespace evp::eval {

/// How the estimate is brought onto the ground truth before errors are measured.
enum class Alignment {
  kNone,  ///< compare as given
  kSe3,   ///< rotation + translation (metric estimates)
  kSim3,  ///< rotation + translation + scale (monocular estimates without metric scale)
};
/// "none" | "se3" | "sim3"; EvalError otherwise.
Alignment ParseAlignment(const std::string& name);
std::string AlignmentName(Alignment a);

/// Summary of a set of non-negative errors.
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0, mean = 0, median = 0, std = 0, min = 0, max = 0;
};
/// Statistics of `values` (median of an even count: mean of the two middle values).
ErrorStats ComputeStats(std::vector<double> values);

/// Association and alignment shared by ATE and RPE.
struct AteOptions {
  double max_dt_s = 0.01;  ///< largest timestamp difference of an associated pair, s
  double offset_s = 0.0;   ///< added to estimate timestamps before association, s
  Alignment align = Alignment::kSe3;
};

/// ATE of an estimate against ground truth.
struct AteResult {
  Alignment align = Alignment::kSe3;
  Sim3 gt_from_est;    ///< the alignment applied to estimated positions
  ErrorStats error_m;  ///< position errors after alignment, m
  std::size_t gt_poses = 0, est_poses = 0;
  double gt_length_m = 0.0;  ///< ground-truth path length over the matched poses, m
  double duration_s = 0.0;   ///< time span of the matched poses, s
  // Per associated pair, in time order (for plots):
  std::vector<double> t_s;                     ///< ground-truth timestamps
  std::vector<Eigen::Vector3d> gt_m;           ///< ground-truth positions
  std::vector<Eigen::Vector3d> est_aligned_m;  ///< aligned estimated positions
  std::vector<double> errors_m;                ///< |gt - aligned estimate|
};

/// Associates, aligns (options.align) and measures position errors. Throws EvalError on fewer
/// than 3 pairs, no overlap, or no motion.
AteResult ComputeAte(const Trajectory& gt, const Trajectory& est, const AteOptions& options);

/// What the RPE delta counts.
enum class DeltaUnit {
  kMetres,   ///< KITTI: segments of `delta` metres of ground-truth path
  kSeconds,  ///< TUM: pose pairs `delta` seconds apart
  kFrames,   ///< TUM: pose pairs `delta` associated frames apart
};
/// "m" | "s" | "frames"; EvalError otherwise.
DeltaUnit ParseDeltaUnit(const std::string& name);
std::string DeltaUnitName(DeltaUnit u);

struct RpeOptions {
  double delta = 10.0;  ///< segment size in `unit`
  DeltaUnit unit = DeltaUnit::kMetres;
  int step = 1;                        ///< stride between segment start frames (KITTI uses 10)
  double min_segment_length_m = 0.01;  ///< shorter segments are left out of the per-metre figures
  double max_dt_s = 0.01;              ///< association tolerance, s
  double offset_s = 0.0;               ///< added to estimate timestamps, s
  /// kSim3: scale the estimate by the Umeyama scale first (up-to-scale estimates); kNone / kSe3:
  /// as given (relative errors do not depend on a rigid alignment).
  Alignment align = Alignment::kNone;
};

/// RPE. For each segment (pose i to pose j) E = (est_i^-1 est_j)^-1 (gt_i^-1 gt_j); translation
/// error |t(E)|, rotation error the angle of R(E).
struct RpeResult {
  RpeOptions options;
  double scale = 1.0;     ///< scale applied to the estimate
  std::size_t pairs = 0;  ///< associated poses
  ErrorStats trans_m;     ///< translation errors per segment, m
  ErrorStats rot_deg;     ///< rotation errors per segment, deg
  /// Mean of (translation error / segment length) in % and of (rotation error / length) in
  /// deg/m: KITTI's figures. The segment length is `delta` for metres, otherwise the ground-truth
  /// path length between the two poses.
  double trans_percent = 0.0;
  double rot_deg_per_m = 0.0;
  std::size_t normalized_segments = 0;  ///< segments in the per-metre figures
  std::vector<double> t_s;              ///< start time of each segment
  std::vector<double> trans_errors_m, rot_errors_deg;
};

/// Throws EvalError when no segment fits (e.g. the path is shorter than delta metres).
RpeResult ComputeRpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& options);

}  // namespace evp::eval
