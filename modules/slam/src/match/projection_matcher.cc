#include "evp/slam/match/projection_matcher.h"

#include <algorithm>
#include <climits>
#include <cstdlib>

#include "evp/slam/match/hamming.h"
#include "evp/slam/match/rotation_histogram.h"

namespace evp::slam {
namespace {

// How one search flavour selects among the candidates of a query.
struct SearchRule {
  int max_distance = 0;
  double ratio = 1.0;                  // best < ratio * second (>= 1: no ratio test)
  bool ratio_same_level_only = false;  // apply the ratio only if both are on one level
  bool unique = true;                  // one query per frame keypoint (closest wins)
  bool check_orientation = false;
  const ScaleLevels* chi2_scales = nullptr;  // non-null: reprojection gate
  double chi2 = 0.0;
};

int ClampLevel(int level, const ScaleLevels& scales) {
  return std::clamp(level, 0, scales.num_levels - 1);
}

int Search(const MatcherOptions& options, const SearchRule& rule,
           const std::vector<ProjectionQuery>& queries, const cv::Mat& query_descriptors,
           const FeatureView& frame, const std::vector<bool>* taken, std::vector<int>* matches) {
  const int nq = static_cast<int>(queries.size());
  if (frame.grid == nullptr || !IsDescriptorMatrix(query_descriptors, nq) ||
      !IsDescriptorMatrix(frame.descriptors, frame.size()) ||
      (taken != nullptr && static_cast<int>(taken->size()) != frame.size())) {
    std::abort();
  }
  matches->assign(nq, -1);
  std::vector<int> owner(rule.unique ? frame.size() : 0, -1);
  std::vector<int> owner_distance(rule.unique ? frame.size() : 0, INT_MAX);
  std::vector<std::size_t> candidates;
  int count = 0;
  for (int q = 0; q < nq; ++q) {
    const ProjectionQuery& query = queries[q];
    frame.grid->GetFeaturesInArea(query.u_px, query.v_px, query.radius_px, query.min_level,
                                  query.max_level, &candidates);
    int best = INT_MAX, second = INT_MAX, best_idx = -1, best_level = -1, second_level = -1;
    for (std::size_t c : candidates) {
      const int idx = static_cast<int>(c);
      if (taken != nullptr && (*taken)[idx]) continue;
      const cv::KeyPoint& kp = frame.keypoints[idx];
      if (rule.chi2_scales != nullptr) {
        const double ex = query.u_px - kp.pt.x, ey = query.v_px - kp.pt.y;
        const int level = ClampLevel(kp.octave, *rule.chi2_scales);
        if ((ex * ex + ey * ey) * rule.chi2_scales->inv_sigma2[level] > rule.chi2) continue;
      }
      const int d = HammingDistance(query_descriptors, q, frame.descriptors, idx);
      if (d < best) {
        second = best;
        second_level = best_level;
        best = d;
        best_level = kp.octave;
        best_idx = idx;
      } else if (d < second) {
        second = d;
        second_level = kp.octave;
      }
    }
    if (best_idx < 0 || best > rule.max_distance) continue;
    if (rule.ratio < 1.0 && second != INT_MAX &&
        (!rule.ratio_same_level_only || best_level == second_level) &&
        static_cast<double>(best) > rule.ratio * second) {
      continue;
    }
    if (rule.unique) {
      if (owner_distance[best_idx] <= best) continue;
      if (owner[best_idx] >= 0) {
        (*matches)[owner[best_idx]] = -1;
        --count;
      }
      owner[best_idx] = q;
      owner_distance[best_idx] = best;
    }
    (*matches)[q] = best_idx;
    ++count;
  }

  if (rule.check_orientation) {
    RotationHistogram histogram(options.rotation_bins, options.rotation_min_bin_ratio);
    for (int q = 0; q < nq; ++q) {
      const int idx = (*matches)[q];
      if (idx >= 0) histogram.Add(queries[q].ref_angle_deg, frame.keypoints[idx].angle, q);
    }
    for (int q : histogram.Outliers()) {
      (*matches)[q] = -1;
      --count;
    }
  }
  return count;
}

}  // namespace

ProjectionQuery MakeLocalMapQuery(const MatcherOptions& options, const ScaleLevels& scales,
                                  float u_px, float v_px, int predicted_level, float view_cos,
                                  float radius_multiplier) {
  const int level = ClampLevel(predicted_level, scales);
  const double base =
      view_cos > options.view_cos_narrow ? options.radius_narrow_px : options.radius_wide_px;
  ProjectionQuery q;
  q.u_px = u_px;
  q.v_px = v_px;
  q.radius_px = static_cast<float>(options.local_map_radius_th * radius_multiplier * base *
                                   scales.scale[level]);
  q.min_level = std::max(0, level - 1);
  q.max_level = level;
  return q;
}

ProjectionQuery MakeLastFrameQuery(const MatcherOptions& options, const ScaleLevels& scales,
                                   float u_px, float v_px, int last_level, float last_angle_deg,
                                   float radius_multiplier) {
  const int level = ClampLevel(last_level, scales);
  ProjectionQuery q;
  q.u_px = u_px;
  q.v_px = v_px;
  q.radius_px =
      static_cast<float>(options.last_frame_radius_px * radius_multiplier * scales.scale[level]);
  q.min_level = std::max(0, level - 1);
  q.max_level = level + 1;
  q.ref_angle_deg = last_angle_deg;
  return q;
}

ProjectionQuery MakeFuseQuery(const MatcherOptions& options, const ScaleLevels& scales, float u_px,
                              float v_px, int predicted_level) {
  const int level = ClampLevel(predicted_level, scales);
  ProjectionQuery q;
  q.u_px = u_px;
  q.v_px = v_px;
  q.radius_px = static_cast<float>(options.fuse_radius_px * scales.scale[level]);
  q.min_level = std::max(0, level - 1);
  q.max_level = level;
  return q;
}

int SearchByProjection(const MatcherOptions& options, const std::vector<ProjectionQuery>& queries,
                       const cv::Mat& query_descriptors, const FeatureView& frame,
                       const std::vector<bool>* taken, std::vector<int>* matches) {
  SearchRule rule;
  rule.max_distance = options.th_high;
  rule.ratio = options.local_map_ratio;
  rule.ratio_same_level_only = true;
  return Search(options, rule, queries, query_descriptors, frame, taken, matches);
}

int SearchByProjectionFromLastFrame(const MatcherOptions& options,
                                    const std::vector<ProjectionQuery>& queries,
                                    const cv::Mat& query_descriptors, const FeatureView& frame,
                                    const std::vector<bool>* taken, std::vector<int>* matches) {
  SearchRule rule;
  rule.max_distance = options.th_high;
  rule.check_orientation = options.last_frame_check_orientation;
  return Search(options, rule, queries, query_descriptors, frame, taken, matches);
}

int SearchForFuse(const MatcherOptions& options, const ScaleLevels& scales,
                  const std::vector<ProjectionQuery>& queries, const cv::Mat& query_descriptors,
                  const FeatureView& keyframe, std::vector<int>* matches) {
  SearchRule rule;
  rule.max_distance = options.th_low;
  rule.unique = false;
  rule.chi2_scales = &scales;
  rule.chi2 = options.fuse_chi2;
  return Search(options, rule, queries, query_descriptors, keyframe, nullptr, matches);
}

}  // namespace evp::slam
