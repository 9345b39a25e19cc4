#pragma once
/// Buckets of undistorted keypoints for fast area queries (ORB-SLAM's 64 x 48 frame grid).

#include <cstddef>
#include <cstdint>
#include <opencv2/core/types.hpp>
#include <vector>

#include "evp/slam/camera/camera_model.h"

namespace evp::slam {

/// A grid of cells over the undistorted image bounds, each listing the indices of the
/// keypoints inside it. Stores its own copy of positions and levels (no pointers into the
/// caller's data). A plain value: copyable, immutable after Assign(), thread-safe for reads.
/// The cells are one index array sorted by cell with an offset per cell (compressed rows):
/// a keyframe keeps its grid, and 64 x 48 separate vectors would cost ~100 KB each.
class FeatureGrid {
 public:
  static constexpr int kDefaultCols = 64;  ///< ORB-SLAM's FRAME_GRID_COLS
  static constexpr int kDefaultRows = 48;  ///< ORB-SLAM's FRAME_GRID_ROWS

  /// An empty grid (no cells; every query returns nothing).
  FeatureGrid() = default;
  /// A grid of `cols` x `rows` cells over `bounds` (undistorted px). cols, rows >= 1 and
  /// non-empty bounds, else aborts (programmer error).
  explicit FeatureGrid(const ImageBounds& bounds, int cols = kDefaultCols, int rows = kDefaultRows);

  /// Replaces the content with `undistorted_keypoints` (pt in undistorted px, octave = level).
  /// Keypoints outside the bounds are not stored (queries never return them).
  void Assign(const std::vector<cv::KeyPoint>& undistorted_keypoints);

  /// Indices of the keypoints with |x - kp.x| < r and |y - kp.y| < r (a square window, as in
  /// ORB-SLAM) and min_level <= octave <= max_level. A negative min_level means no lower
  /// bound; a negative max_level means no upper bound. Indices in increasing cell order.
  std::vector<std::size_t> GetFeaturesInArea(double x, double y, double r, int min_level = -1,
                                             int max_level = -1) const;

  /// Like GetFeaturesInArea but appends to `out` (cleared first), for reuse of storage.
  void GetFeaturesInArea(double x, double y, double r, int min_level, int max_level,
                         std::vector<std::size_t>* out) const;

  /// Cell of point (x, y); false if outside the bounds.
  bool CellOf(double x, double y, int* col, int* row) const;

  const ImageBounds& bounds() const { return bounds_; }
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  /// Number of keypoints given to the last Assign() (stored or not).
  std::size_t size() const { return levels_.size(); }
  /// Indices stored in cell (col, row), increasing. col, row inside the grid.
  std::vector<std::size_t> cell(int col, int row) const;

 private:
  ImageBounds bounds_;
  int cols_ = 0;
  int rows_ = 0;
  double inv_cell_w_ = 0.0;
  double inv_cell_h_ = 0.0;
  /// Keypoint indices of cell k are cell_index_[cell_start_[k] .. cell_start_[k + 1]).
  std::vector<uint32_t> cell_start_;
  std::vector<uint32_t> cell_index_;
  std::vector<cv::Point2f> points_;
  std::vector<int> levels_;
};

}  // namespace evp::slam
