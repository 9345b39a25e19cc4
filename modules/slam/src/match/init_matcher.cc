#include "evp/slam/match/init_matcher.h"

#include <climits>
#include <cstdlib>

#include "evp/slam/match/hamming.h"
#include "evp/slam/match/rotation_histogram.h"

namespace evp::slam {

int MatchForInitialization(const MatcherOptions& options, const FeatureView& frame1,
                           const FeatureView& frame2, std::vector<cv::Point2f>* prev_matched,
                           std::vector<int>* matches12) {
  const int n1 = frame1.size(), n2 = frame2.size();
  if (frame2.grid == nullptr || static_cast<int>(prev_matched->size()) != n1 ||
      !IsDescriptorMatrix(frame1.descriptors, n1) || !IsDescriptorMatrix(frame2.descriptors, n2)) {
    std::abort();
  }
  matches12->assign(n1, -1);
  std::vector<int> matched21(n2, -1);
  std::vector<int> distance21(n2, INT_MAX);
  std::vector<std::size_t> candidates;
  int count = 0;
  for (int i1 = 0; i1 < n1; ++i1) {
    const int level = frame1.keypoints[i1].octave;
    if (level > 0) continue;
    const cv::Point2f& prev = (*prev_matched)[i1];
    frame2.grid->GetFeaturesInArea(prev.x, prev.y, options.init_window_px, level, level,
                                   &candidates);
    int best = INT_MAX, second = INT_MAX, best_i2 = -1;
    for (std::size_t c : candidates) {
      const int i2 = static_cast<int>(c);
      const int d = HammingDistance(frame1.descriptors, i1, frame2.descriptors, i2);
      if (distance21[i2] <= d) continue;  // already taken by a closer match
      if (d < best) {
        second = best;
        best = d;
        best_i2 = i2;
      } else if (d < second) {
        second = d;
      }
    }
    if (best_i2 < 0 || best > options.th_low) continue;
    if (static_cast<double>(best) >= options.init_ratio * second) continue;
    if (matched21[best_i2] >= 0) {
      (*matches12)[matched21[best_i2]] = -1;
      --count;
    }
    (*matches12)[i1] = best_i2;
    matched21[best_i2] = i1;
    distance21[best_i2] = best;
    ++count;
  }

  if (options.init_check_orientation) {
    RotationHistogram histogram(options.rotation_bins, options.rotation_min_bin_ratio);
    for (int i1 = 0; i1 < n1; ++i1) {
      const int i2 = (*matches12)[i1];
      if (i2 >= 0) histogram.Add(frame1.keypoints[i1].angle, frame2.keypoints[i2].angle, i1);
    }
    for (int i1 : histogram.Outliers()) {
      (*matches12)[i1] = -1;
      --count;
    }
  }

  for (int i1 = 0; i1 < n1; ++i1) {
    const int i2 = (*matches12)[i1];
    if (i2 >= 0) (*prev_matched)[i1] = frame2.keypoints[i2].pt;
  }
  return count;
}

}  // namespace evp::slam
