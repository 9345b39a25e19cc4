#include "evp/eval/associate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace evp::eval {

namespace {

std::string Range(const Trajectory& t) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "[%.6f, %.6f] s (%zu poses)", t.poses.front().t_s,
                t.poses.back().t_s, t.poses.size());
  return buf;
}

}  // namespace

std::vector<PosePair> Associate(const Trajectory& gt, const Trajectory& est, double max_dt_s,
                                double offset_s) {
  if (gt.poses.empty() || est.poses.empty()) throw EvalError("association: empty trajectory");
  if (!(max_dt_s >= 0.0)) throw EvalError("association: max_dt must be >= 0");
  const double g0 = gt.poses.front().t_s, g1 = gt.poses.back().t_s;
  const double e0 = est.poses.front().t_s + offset_s, e1 = est.poses.back().t_s + offset_s;
  if (e1 < g0 - max_dt_s || e0 > g1 + max_dt_s) {
    throw EvalError("no time overlap: ground truth " + Range(gt) + ", estimate " + Range(est) +
                    (offset_s != 0.0 ? " (plus offset " + std::to_string(offset_s) + " s)" : ""));
  }
  struct Candidate {
    double dt;
    std::size_t gt, est;
  };
  std::vector<Candidate> candidates;
  std::vector<double> gt_times(gt.poses.size());
  for (std::size_t i = 0; i < gt.poses.size(); ++i) gt_times[i] = gt.poses[i].t_s;
  for (std::size_t j = 0; j < est.poses.size(); ++j) {
    const double t = est.poses[j].t_s + offset_s;
    auto it = std::lower_bound(gt_times.begin(), gt_times.end(), t - max_dt_s);
    for (; it != gt_times.end() && *it <= t + max_dt_s; ++it) {
      candidates.push_back({std::abs(*it - t), std::size_t(it - gt_times.begin()), j});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.dt < b.dt; });
  std::vector<bool> gt_used(gt.poses.size(), false), est_used(est.poses.size(), false);
  std::vector<PosePair> pairs;
  for (const auto& c : candidates) {
    if (gt_used[c.gt] || est_used[c.est]) continue;
    gt_used[c.gt] = est_used[c.est] = true;
    pairs.push_back({c.gt, c.est});
  }
  if (pairs.empty()) {
    throw EvalError("no timestamps within " + std::to_string(max_dt_s) + " s: ground truth " +
                    Range(gt) + ", estimate " + Range(est));
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const PosePair& a, const PosePair& b) { return a.est < b.est; });
  return pairs;
}

}  // namespace evp::eval
