#include "evp/eval/metrics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "evp/eval/associate.h"

namespace evp::eval {

Alignment ParseAlignment(const std::string& name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSe3;
  if (name == "sim3") return Alignment::kSim3;
  throw EvalError("alignment must be none, se3 or sim3, not '" + name + "'");
}

std::string AlignmentName(Alignment a) {
  switch (a) {
    case Alignment::kNone:
      return "none";
    case Alignment::kSe3:
      return "se3";
    case Alignment::kSim3:
      return "sim3";
  }
  return "?";
}

DeltaUnit ParseDeltaUnit(const std::string& name) {
  if (name == "m") return DeltaUnit::kMetres;
  if (name == "s") return DeltaUnit::kSeconds;
  if (name == "frames" || name == "f") return DeltaUnit::kFrames;
  throw EvalError("delta unit must be m, s or frames, not '" + name + "'");
}

std::string DeltaUnitName(DeltaUnit u) {
  switch (u) {
    case DeltaUnit::kMetres:
      return "m";
    case DeltaUnit::kSeconds:
      return "s";
    case DeltaUnit::kFrames:
      return "frames";
  }
  return "?";
}

ErrorStats ComputeStats(std::vector<double> v) {
  ErrorStats s;
  s.count = v.size();
  if (v.empty()) return s;
  double sum = 0.0, sq = 0.0;
  for (double x : v) {
    sum += x;
    sq += x * x;
  }
  const double n = double(v.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sq / n);
  s.std = std::sqrt(std::max(0.0, sq / n - s.mean * s.mean));
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  const std::size_t m = v.size() / 2;
  s.median = v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  return s;
}

namespace {

struct Matched {
  std::vector<double> t_s;
  std::vector<Eigen::Isometry3d> gt, est;
};

Matched Match(const Trajectory& gt, const Trajectory& est, double max_dt_s, double offset_s) {
  const std::vector<PosePair> pairs = Associate(gt, est, max_dt_s, offset_s);
  if (pairs.size() < 3) {
    throw EvalError("only " + std::to_string(pairs.size()) +
                    " associated pose pairs (need at least 3; max_dt " + std::to_string(max_dt_s) +
                    " s)");
  }
  Matched m;
  for (const auto& p : pairs) {
    m.t_s.push_back(gt.poses[p.gt].t_s);
    m.gt.push_back(gt.poses[p.gt].world_from_camera);
    m.est.push_back(est.poses[p.est].world_from_camera);
  }
  return m;
}

std::vector<Eigen::Vector3d> Positions(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(poses.size());
  for (const auto& p : poses) out.push_back(p.translation());
  return out;
}

std::vector<double> PathLength(const std::vector<Eigen::Isometry3d>& poses) {
  std::vector<double> d(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    d[i] = d[i - 1] + (poses[i].translation() - poses[i - 1].translation()).norm();
  }
  return d;
}

}  // namespace

AteResult ComputeAte(const Trajectory& gt, const Trajectory& est, const AteOptions& options) {
  const Matched m = Match(gt, est, options.max_dt_s, options.offset_s);
  const std::vector<Eigen::Vector3d> g = Positions(m.gt), e = Positions(m.est);
  AteResult r;
  r.align = options.align;
  if (options.align == Alignment::kNone) {
    // Still reject a trajectory without motion: its error would be meaningless.
    AlignUmeyama(e, g, false);
  } else {
    r.gt_from_est = AlignUmeyama(e, g, options.align == Alignment::kSim3);
  }
  r.gt_poses = gt.size();
  r.est_poses = est.size();
  r.t_s = m.t_s;
  r.gt_m = g;
  for (std::size_t i = 0; i < e.size(); ++i) {
    r.est_aligned_m.push_back(r.gt_from_est * e[i]);
    r.errors_m.push_back((g[i] - r.est_aligned_m.back()).norm());
  }
  r.error_m = ComputeStats(r.errors_m);
  r.gt_length_m = PathLength(m.gt).back();
  r.duration_s = m.t_s.back() - m.t_s.front();
  return r;
}

RpeResult ComputeRpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& o) {
  if (!(o.delta > 0.0)) throw EvalError("rpe: delta must be > 0");
  if (o.unit == DeltaUnit::kFrames && o.delta != std::floor(o.delta)) {
    throw EvalError("rpe: a delta in frames must be a whole number");
  }
  if (o.step < 1) throw EvalError("rpe: step must be >= 1");
  Matched m = Match(gt, est, o.max_dt_s, o.offset_s);
  RpeResult r;
  r.options = o;
  r.pairs = m.t_s.size();
  if (o.align == Alignment::kSim3) {
    r.scale = AlignUmeyama(Positions(m.est), Positions(m.gt), true).scale;
    for (auto& p : m.est) p.translation() *= r.scale;
  } else {
    AlignUmeyama(Positions(m.est), Positions(m.gt), false);  // rejects no motion
  }
  const std::vector<double> dist = PathLength(m.gt);
  const std::size_t n = m.t_s.size();
  std::vector<double> trans_per_m, rot_per_m;
  for (std::size_t i = 0; i < n; i += std::size_t(o.step)) {
    std::size_t j = 0;
    double length = 0.0;
    if (o.unit == DeltaUnit::kMetres) {
      const auto it = std::lower_bound(dist.begin() + long(i), dist.end(), dist[i] + o.delta);
      if (it == dist.end()) break;
      j = std::size_t(it - dist.begin());
      length = o.delta;
    } else if (o.unit == DeltaUnit::kSeconds) {
      const double target = m.t_s[i] + o.delta;
      if (target > m.t_s.back() + o.max_dt_s) break;
      auto it = std::lower_bound(m.t_s.begin() + long(i), m.t_s.end(), target);
      if (it == m.t_s.end() || (it != m.t_s.begin() && target - *(it - 1) < *it - target)) --it;
      j = std::size_t(it - m.t_s.begin());
      length = dist[j] - dist[i];
    } else {
      j = i + std::size_t(o.delta);
      if (j >= n) break;
      length = dist[j] - dist[i];
    }
    if (j <= i) continue;
    const Eigen::Isometry3d rel_gt = m.gt[i].inverse() * m.gt[j];
    const Eigen::Isometry3d rel_est = m.est[i].inverse() * m.est[j];
    const Eigen::Isometry3d e = rel_est.inverse() * rel_gt;
    const double t_err = e.translation().norm();
    const double r_err = Eigen::AngleAxisd(e.linear()).angle() * 180.0 / M_PI;
    r.t_s.push_back(m.t_s[i]);
    r.trans_errors_m.push_back(t_err);
    r.rot_errors_deg.push_back(r_err);
    if (length >= o.min_segment_length_m) {
      trans_per_m.push_back(t_err / length);
      rot_per_m.push_back(r_err / length);
    }
  }
  if (r.t_s.empty()) {
    throw EvalError("rpe: no segment of " + std::to_string(o.delta) + " " + DeltaUnitName(o.unit) +
                    " fits (ground-truth path " + std::to_string(dist.back()) + " m over " +
                    std::to_string(m.t_s.back() - m.t_s.front()) + " s, " + std::to_string(n) +
                    " pairs)");
  }
  r.trans_m = ComputeStats(r.trans_errors_m);
  r.rot_deg = ComputeStats(r.rot_errors_deg);
  r.normalized_segments = trans_per_m.size();
  if (!trans_per_m.empty()) {
    r.trans_percent = 100.0 * std::accumulate(trans_per_m.begin(), trans_per_m.end(), 0.0) /
                      double(trans_per_m.size());
    r.rot_deg_per_m =
        std::accumulate(rot_per_m.begin(), rot_per_m.end(), 0.0) / double(rot_per_m.size());
  }
  return r;
}

}  // namespace evp::eval
