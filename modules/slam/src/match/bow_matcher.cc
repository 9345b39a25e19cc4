#include "evp/slam/match/bow_matcher.h"

#include <climits>

#include "evp/slam/match/hamming.h"
#include "evp/slam/match/rotation_histogram.h"

namespace evp::slam {

int SearchByBoW(const MatcherOptions& options, double ratio, bool check_orientation,
                const FeatureView& a, const FeatureVector& a_nodes,
                const std::vector<bool>& a_mask, const FeatureView& b,
                const FeatureVector& b_nodes, std::vector<int>* matches) {
  const int na = a.descriptors.rows, nb = b.descriptors.rows;
  matches->assign(na, -1);
  std::vector<int> owner(nb, -1), owner_distance(nb, INT_MAX);
  auto ia = a_nodes.begin();
  auto ib = b_nodes.begin();
  while (ia != a_nodes.end() && ib != b_nodes.end()) {
    if (ia->first < ib->first) {
      ia = a_nodes.lower_bound(ib->first);
      continue;
    }
    if (ib->first < ia->first) {
      ib = b_nodes.lower_bound(ia->first);
      continue;
    }
    for (int i : ia->second) {
      if (i < 0 || i >= na || (!a_mask.empty() && !a_mask[i])) continue;
      const uint8_t* d1 = a.descriptors.ptr<uint8_t>(i);
      int best = INT_MAX, second = INT_MAX, best_j = -1;
      for (int j : ib->second) {
        if (j < 0 || j >= nb) continue;
        const int d = HammingDistance(d1, b.descriptors.ptr<uint8_t>(j));
        if (d < best) {
          second = best;
          best = d;
          best_j = j;
        } else if (d < second) {
          second = d;
        }
      }
      if (best_j < 0 || best > options.th_low) continue;
      if (second != INT_MAX && static_cast<double>(best) >= ratio * second) continue;
      if (owner_distance[best_j] <= best) continue;
      if (owner[best_j] >= 0) (*matches)[owner[best_j]] = -1;
      owner[best_j] = i;
      owner_distance[best_j] = best;
      (*matches)[i] = best_j;
    }
    ++ia;
    ++ib;
  }
  int count = 0;
  for (int j : *matches) count += j >= 0;
  const bool have_angles = static_cast<int>(a.keypoints.size()) == na &&
                           static_cast<int>(b.keypoints.size()) == nb;
  if (check_orientation && have_angles) {
    RotationHistogram histogram(options.rotation_bins, options.rotation_min_bin_ratio);
    for (int i = 0; i < na; ++i) {
      const int j = (*matches)[i];
      if (j >= 0) histogram.Add(a.keypoints[i].angle, b.keypoints[j].angle, i);
    }
    for (int i : histogram.Outliers()) {
      if ((*matches)[i] >= 0) {
        (*matches)[i] = -1;
        --count;
      }
    }
  }
  return count;
}

}  // namespace evp::slam
