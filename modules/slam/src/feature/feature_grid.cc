#include "evp/slam/feature/feature_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace evp::slam {

FeatureGrid::FeatureGrid(const ImageBounds& bounds, int cols, int rows)
    : bounds_(bounds), cols_(cols), rows_(rows) {
  if (cols < 1 || rows < 1 || !(bounds.width() > 0.0) || !(bounds.height() > 0.0)) std::abort();
  inv_cell_w_ = cols_ / bounds_.width();
  inv_cell_h_ = rows_ / bounds_.height();
  cell_start_.assign(static_cast<std::size_t>(cols_) * rows_ + 1, 0);
}

bool FeatureGrid::CellOf(double x, double y, int* col, int* row) const {
  if (cell_start_.empty() || !bounds_.Contains(x, y)) return false;
  *col = std::min(cols_ - 1, static_cast<int>((x - bounds_.min_x) * inv_cell_w_));
  *row = std::min(rows_ - 1, static_cast<int>((y - bounds_.min_y) * inv_cell_h_));
  return true;
}

void FeatureGrid::Assign(const std::vector<cv::KeyPoint>& keypoints) {
  if (cell_start_.empty()) return;
  points_.resize(keypoints.size());
  levels_.resize(keypoints.size());
  // Counting sort by cell: cell_start_[k + 1] first counts cell k, then becomes its end.
  constexpr int kOutside = -1;
  std::vector<int> cell_of(keypoints.size(), kOutside);
  std::fill(cell_start_.begin(), cell_start_.end(), 0);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    points_[i] = keypoints[i].pt;
    levels_[i] = keypoints[i].octave;
    int c, r;
    if (CellOf(keypoints[i].pt.x, keypoints[i].pt.y, &c, &r)) {
      cell_of[i] = r * cols_ + c;
      ++cell_start_[cell_of[i] + 1];
    }
  }
  for (std::size_t k = 1; k < cell_start_.size(); ++k) cell_start_[k] += cell_start_[k - 1];
  cell_index_.resize(cell_start_.back());
  std::vector<uint32_t> next(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < keypoints.size(); ++i) {
    if (cell_of[i] != kOutside) cell_index_[next[cell_of[i]]++] = static_cast<uint32_t>(i);
  }
}

std::vector<std::size_t> FeatureGrid::cell(int col, int row) const {
  const std::size_t k = static_cast<std::size_t>(row) * cols_ + col;
  return std::vector<std::size_t>(cell_index_.begin() + cell_start_[k],
                                  cell_index_.begin() + cell_start_[k + 1]);
}

std::vector<std::size_t> FeatureGrid::GetFeaturesInArea(double x, double y, double r, int min_level,
                                                        int max_level) const {
  std::vector<std::size_t> out;
  GetFeaturesInArea(x, y, r, min_level, max_level, &out);
  return out;
}

void FeatureGrid::GetFeaturesInArea(double x, double y, double r, int min_level, int max_level,
                                    std::vector<std::size_t>* out) const {
  out->clear();
  if (cell_start_.empty() || !(r >= 0.0) || !std::isfinite(x) || !std::isfinite(y)) return;
  const double fx0 = std::floor((x - r - bounds_.min_x) * inv_cell_w_);
  const double fx1 = std::floor((x + r - bounds_.min_x) * inv_cell_w_);
  const double fy0 = std::floor((y - r - bounds_.min_y) * inv_cell_h_);
  const double fy1 = std::floor((y + r - bounds_.min_y) * inv_cell_h_);
  if (fx1 < 0.0 || fy1 < 0.0 || fx0 >= cols_ || fy0 >= rows_) return;
  const int c0 = static_cast<int>(std::max(0.0, fx0));
  const int c1 = static_cast<int>(std::min<double>(cols_ - 1, fx1));
  const int r0 = static_cast<int>(std::max(0.0, fy0));
  const int r1 = static_cast<int>(std::min<double>(rows_ - 1, fy1));
  const bool check_min = min_level >= 0;
  const bool check_max = max_level >= 0;
  for (int row = r0; row <= r1; ++row) {
    const std::size_t row_start = static_cast<std::size_t>(row) * cols_;
    // The cells c0..c1 of a row are contiguous in cell_index_.
    const uint32_t end = cell_start_[row_start + c1 + 1];
    for (uint32_t k = cell_start_[row_start + c0]; k < end; ++k) {
      const std::size_t i = cell_index_[k];
      const int level = levels_[i];
      if (check_min && level < min_level) continue;
      if (check_max && level > max_level) continue;
      if (std::abs(points_[i].x - x) < r && std::abs(points_[i].y - y) < r) out->push_back(i);
    }
  }
}

}  // namespace evp::slam
