#include "evp/slam/match/brute_force_matcher.h"

#include <climits>
#include <cstdlib>

#include "evp/slam/match/hamming.h"
#include "evp/slam/match/rotation_histogram.h"

namespace evp::slam {

int MatchBruteForce(const MatcherOptions& options, const FeatureView& query,
                    const std::vector<bool>& query_mask, const FeatureView& train,
                    std::vector<int>* matches) {
  const int nq = query.descriptors.rows, nt = train.descriptors.rows;
  if (!query_mask.empty() && static_cast<int>(query_mask.size()) != nq) std::abort();
  matches->assign(nq, -1);
  std::vector<int> owner(nt, -1), owner_distance(nt, INT_MAX);
  int count = 0;
  for (int i = 0; i < nq; ++i) {
    if (!query_mask.empty() && !query_mask[i]) continue;
    const uint8_t* d1 = query.descriptors.ptr<uint8_t>(i);
    int best = INT_MAX, second = INT_MAX, best_j = -1;
    for (int j = 0; j < nt; ++j) {
      const int d = HammingDistance(d1, train.descriptors.ptr<uint8_t>(j));
      if (d < best) {
        second = best;
        best = d;
        best_j = j;
      } else if (d < second) {
        second = d;
      }
    }
    if (best_j < 0 || best > options.th_low) continue;
    if (second != INT_MAX && static_cast<double>(best) >= options.brute_force_ratio * second) {
      continue;
    }
    if (owner_distance[best_j] <= best) continue;
    if (owner[best_j] >= 0) {
      (*matches)[owner[best_j]] = -1;
      --count;
    }
    owner[best_j] = i;
    owner_distance[best_j] = best;
    (*matches)[i] = best_j;
    ++count;
  }

  const bool have_angles = static_cast<int>(query.keypoints.size()) == nq &&
                           static_cast<int>(train.keypoints.size()) == nt;
  if (options.brute_force_check_orientation && have_angles) {
    RotationHistogram histogram(options.rotation_bins, options.rotation_min_bin_ratio);
    for (int i = 0; i < nq; ++i) {
      const int j = (*matches)[i];
      if (j >= 0) histogram.Add(query.keypoints[i].angle, train.keypoints[j].angle, i);
    }
    for (int i : histogram.Outliers()) {
      (*matches)[i] = -1;
      --count;
    }
  }
  return count;
}

}  // namespace evp::slam
