#include "evp/slam/data/features.h"

#include <algorithm>
#include <cmath>

namespace evp::slam {

PyramidScales PyramidScales::Make(int levels, float factor) {
  PyramidScales s;
  s.scale_factor = factor;
  float v = 1.0f;
  for (int l = 0; l < levels; ++l) {
    s.scale.push_back(v);
    s.sigma2.push_back(v * v);
    s.inv_sigma2.push_back(1.0f / (v * v));
    v *= factor;
  }
  return s;
}

Features::Features(std::vector<cv::KeyPoint> keypoints, cv::Mat descriptors, PyramidScales scales,
                   Intrinsics intrinsics, double min_x, double min_y, double max_x, double max_y)
    : keypoints_(std::move(keypoints)),
      descriptors_(std::move(descriptors)),
      scales_(std::move(scales)),
      intrinsics_(intrinsics),
      min_x_(min_x),
      min_y_(min_y),
      max_x_(max_x),
      max_y_(max_y),
      cell_w_inv_(kCols / std::max(max_x - min_x, 1.0)),
      cell_h_inv_(kRows / std::max(max_y - min_y, 1.0)),
      cells_(kCols * kRows) {
  for (int i = 0; i < size(); ++i) {
    const int cx = static_cast<int>(std::floor((keypoints_[i].pt.x - min_x_) * cell_w_inv_));
    const int cy = static_cast<int>(std::floor((keypoints_[i].pt.y - min_y_) * cell_h_inv_));
    if (cx < 0 || cx >= kCols || cy < 0 || cy >= kRows) continue;
    cells_[cy * kCols + cx].push_back(i);
  }
}

std::vector<int> Features::InArea(double x, double y, double r, int min_level,
                                  int max_level) const {
  std::vector<int> out;
  const int x0 = std::max(0, static_cast<int>(std::floor((x - min_x_ - r) * cell_w_inv_)));
  const int x1 = std::min(kCols - 1, static_cast<int>(std::ceil((x - min_x_ + r) * cell_w_inv_)));
  const int y0 = std::max(0, static_cast<int>(std::floor((y - min_y_ - r) * cell_h_inv_)));
  const int y1 = std::min(kRows - 1, static_cast<int>(std::ceil((y - min_y_ + r) * cell_h_inv_)));
  if (x0 >= kCols || x1 < 0 || y0 >= kRows || y1 < 0) return out;
  const bool check_levels = min_level > 0 || max_level >= 0;
  for (int cy = y0; cy <= y1; ++cy) {
    for (int cx = x0; cx <= x1; ++cx) {
      for (int i : cells_[cy * kCols + cx]) {
        const cv::KeyPoint& kp = keypoints_[i];
        if (check_levels) {
          if (kp.octave < min_level) continue;
          if (max_level >= 0 && kp.octave > max_level) continue;
        }
        if (std::abs(kp.pt.x - x) < r && std::abs(kp.pt.y - y) < r) out.push_back(i);
      }
    }
  }
  return out;
}

int DescriptorDistance(const uint8_t* a, const uint8_t* b) {
  const uint64_t* pa = reinterpret_cast<const uint64_t*>(a);
  const uint64_t* pb = reinterpret_cast<const uint64_t*>(b);
  int d = 0;
  for (int i = 0; i < 4; ++i) d += __builtin_popcountll(pa[i] ^ pb[i]);
  return d;
}

}  // namespace evp::slam
