#include "evp/slam/match/brute_force_matcher.h"

#include <climits>
#include <cstdlib>
#include <cstring>

#include "evp/slam/match/hamming.h"
#include "evp/slam/match/rotation_histogram.h"

namespace evp::slam {
namespace {

// Nearest and second-nearest train rows of one query descriptor.
struct Nearest {
  int best = INT_MAX, second = INT_MAX, best_j = -1;
};

template <class Distance>
inline Nearest FindNearest(const uint8_t* d1, const cv::Mat& train, Distance distance) {
  Nearest n;
  for (int j = 0; j < train.rows; ++j) {
    const int d = distance(d1, train.ptr<uint8_t>(j));
    if (d < n.best) {
      n.second = n.best;
      n.best = d;
      n.best_j = j;
    } else if (d < n.second) {
      n.second = d;
    }
  }
  return n;
}

Nearest FindNearestPortable(const uint8_t* d1, const cv::Mat& train) {
  return FindNearest(d1, train,
                     [](const uint8_t* a, const uint8_t* b) { return HammingDistance(a, b); });
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__POPCNT__)
// The brute-force loop dominates relocalisation: on x86 CPUs with the popcount instruction
// (checked at run time) use it even though the build targets baseline x86-64.
__attribute__((target("popcnt"))) Nearest FindNearestPopcnt(const uint8_t* d1,
                                                            const cv::Mat& train) {
  return FindNearest(d1, train, [](const uint8_t* a, const uint8_t* b) {
    int dist = 0;
    for (int w = 0; w < 4; ++w) {
      uint64_t x, y;
      std::memcpy(&x, a + 8 * w, 8);
      std::memcpy(&y, b + 8 * w, 8);
      dist += __builtin_popcountll(x ^ y);
    }
    return dist;
  });
}
bool HavePopcnt() { return __builtin_cpu_supports("popcnt"); }
#else
Nearest FindNearestPopcnt(const uint8_t* d1, const cv::Mat& train) {
  return FindNearestPortable(d1, train);
}
bool HavePopcnt() { return false; }
#endif

}  // namespace

int MatchBruteForce(const MatcherOptions& options, const FeatureView& query,
                    const std::vector<bool>& query_mask, const FeatureView& train,
                    std::vector<int>* matches) {
  const int nq = query.descriptors.rows, nt = train.descriptors.rows;
  if ((!query_mask.empty() && static_cast<int>(query_mask.size()) != nq) ||
      !IsDescriptorMatrix(query.descriptors, nq) || !IsDescriptorMatrix(train.descriptors, nt)) {
    std::abort();
  }
  matches->assign(nq, -1);
  std::vector<int> owner(nt, -1), owner_distance(nt, INT_MAX);
  int count = 0;
  const bool popcnt = HavePopcnt();
  for (int i = 0; i < nq; ++i) {
    if (!query_mask.empty() && !query_mask[i]) continue;
    const uint8_t* d1 = query.descriptors.ptr<uint8_t>(i);
    const Nearest n = popcnt ? FindNearestPopcnt(d1, train.descriptors)
                             : FindNearestPortable(d1, train.descriptors);
    const int best = n.best, second = n.second, best_j = n.best_j;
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
