#pragma once
/// Options of the ORB extractor (ORB-SLAM2's ORBextractor.* settings and its constants).

#include "evp/common/options.h"

namespace evp::slam {

/// ORB extractor options. The per-level quota is a geometric series: level l gets
/// num_features * (1 - 1/s) / (1 - (1/s)^n) * (1/s)^l features (s = scale_factor, n = levels).
struct OrbOptions {
  int num_features = 1000;          ///< target features per image (all levels)
  double scale_factor = 1.2;        ///< scale between pyramid levels, > 1
  int num_levels = 8;               ///< pyramid levels, >= 1
  int fast_threshold_initial = 20;  ///< FAST threshold tried first in each cell, grey levels
  int fast_threshold_min = 7;       ///< FAST threshold retried in cells with no corner, grey levels
  int edge_threshold = 19;   ///< border without features on every level, px (>= patch radius + 3)
  int patch_size = 31;       ///< BRIEF / orientation patch diameter, px (odd)
  int cell_size_px = 30;     ///< FAST detection cell size, px (ORB-SLAM's W = 30)
  int blur_kernel_size = 7;  ///< Gaussian blur kernel before BRIEF, px (odd)
  double blur_sigma = 2.0;   ///< Gaussian blur sigma before BRIEF, px

  template <class V>
  void Fields(V& v) {
    v("num_features", num_features, "features per image");
    v("scale_factor", scale_factor, "ratio between pyramid levels");
    v("num_levels", num_levels, "pyramid levels");
    v("fast_threshold_initial", fast_threshold_initial, "grey levels");
    v("fast_threshold_min", fast_threshold_min, "grey levels");
    v("edge_threshold", edge_threshold, "px");
    v("patch_size", patch_size, "px");
    v("cell_size_px", cell_size_px, "px");
    v("blur_kernel_size", blur_kernel_size, "px");
    v("blur_sigma", blur_sigma, "px");
  }

  /// Throws evp::ConfigError on out-of-range values (e.g. scale_factor <= 1, num_levels < 1,
  /// thresholds outside 1..254, fast_threshold_min > fast_threshold_initial, even patch size,
  /// edge_threshold < patch_size / 2 + 3).
  void Check() const;
};

}  // namespace evp::slam
