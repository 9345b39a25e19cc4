#include "evp/slam/match/rotation_histogram.h"

#include <cmath>
#include <cstdlib>

namespace evp::slam {

RotationHistogram::RotationHistogram(int bins, double min_bin_ratio)
    : min_bin_ratio_(min_bin_ratio), bins_(bins) {
  if (bins < 1) std::abort();
}

int RotationHistogram::BinOf(float angle1_deg, float angle2_deg) const {
  const int n = static_cast<int>(bins_.size());
  double rot = std::fmod(static_cast<double>(angle1_deg) - angle2_deg, 360.0);
  if (rot < 0.0) rot += 360.0;
  int bin = static_cast<int>(std::lround(rot * n / 360.0));
  if (bin >= n) bin -= n;
  return bin;
}

void RotationHistogram::Add(float angle1_deg, float angle2_deg, int id) {
  if (angle1_deg < 0.0f || angle2_deg < 0.0f) return;
  bins_[BinOf(angle1_deg, angle2_deg)].push_back(id);
}

std::vector<int> RotationHistogram::Outliers() const {
  // The three fullest bins (ORB-SLAM's ComputeThreeMaxima); lower index wins ties.
  int best[3] = {-1, -1, -1};
  std::size_t count[3] = {0, 0, 0};
  for (int b = 0; b < static_cast<int>(bins_.size()); ++b) {
    const std::size_t s = bins_[b].size();
    if (s > count[0]) {
      best[2] = best[1], count[2] = count[1];
      best[1] = best[0], count[1] = count[0];
      best[0] = b, count[0] = s;
    } else if (s > count[1]) {
      best[2] = best[1], count[2] = count[1];
      best[1] = b, count[1] = s;
    } else if (s > count[2]) {
      best[2] = b, count[2] = s;
    }
  }
  const double min_count = min_bin_ratio_ * static_cast<double>(count[0]);
  if (static_cast<double>(count[1]) < min_count) {
    best[1] = best[2] = -1;
  } else if (static_cast<double>(count[2]) < min_count) {
    best[2] = -1;
  }
  std::vector<int> outliers;
  for (int b = 0; b < static_cast<int>(bins_.size()); ++b) {
    if (b == best[0] || b == best[1] || b == best[2]) continue;
    outliers.insert(outliers.end(), bins_[b].begin(), bins_[b].end());
  }
  return outliers;
}

}  // namespace evp::slam
