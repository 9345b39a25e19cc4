#pragma once
/// Thresholds of every ORB matcher (ORB-SLAM2's ORBmatcher constants and call-site values).

#include "evp/common/options.h"

namespace evp::slam {

/// Matcher thresholds. Distances are Hamming bits (0..256), radii are px at pyramid level 0
/// (scaled by the level's scale factor where stated), ratios are best / second-best distance.
struct MatcherOptions {
  int th_high = 100;       ///< loose max distance (projection searches), bits
  int th_low = 50;         ///< strict max distance (init, fuse, triangulation, brute force), bits
  int rotation_bins = 30;  ///< rotation-consistency histogram bins (HISTO_LENGTH)
  double rotation_min_bin_ratio = 0.1;  ///< 2nd/3rd bins kept if >= this fraction of the 1st
  double init_ratio = 0.9;              ///< MatchForInitialization ratio test
  double init_window_px = 100.0;        ///< MatchForInitialization search half-window, px
  bool init_check_orientation = true;   ///< MatchForInitialization rotation histogram
  double local_map_ratio = 0.8;         ///< SearchByProjection (local map) ratio, same-level pairs
  double local_map_radius_th = 1.0;     ///< radius multiplier for the local map search
  double view_cos_narrow = 0.998;       ///< viewing cosine above which the narrow radius applies
  double radius_narrow_px = 2.5;        ///< local map radius, frontal view, px per scale
  double radius_wide_px = 4.0;          ///< local map radius, oblique view, px per scale
  double last_frame_radius_px = 15.0;   ///< motion-model search radius, px per scale (mono)
  bool last_frame_check_orientation = true;  ///< motion-model search rotation histogram
  double fuse_radius_px = 3.0;               ///< fuse search radius, px per scale
  double fuse_chi2 = 5.99;                   ///< fuse reprojection gate, chi2 with 2 dof (95 %)
  double triangulation_ratio = 0.6;  ///< SearchForTriangulation ratio among epipolar candidates
  double triangulation_chi2 = 3.84;  ///< epipolar distance gate, chi2 with 1 dof (95 %)
  double triangulation_epipole_min_px =
      10.0;  ///< reject matches this close to the epipole, px per scale
  bool triangulation_check_orientation = false;  ///< SearchForTriangulation rotation histogram
  double brute_force_ratio = 0.75;               ///< MatchBruteForce (relocalisation) ratio test
  bool brute_force_check_orientation = true;     ///< MatchBruteForce rotation histogram

  template <class V>
  void Fields(V& v) {
    v("th_high", th_high, "bits");
    v("th_low", th_low, "bits");
    v("rotation_bins", rotation_bins, "");
    v("rotation_min_bin_ratio", rotation_min_bin_ratio, "");
    v("init_ratio", init_ratio, "");
    v("init_window_px", init_window_px, "px");
    v("init_check_orientation", init_check_orientation, "");
    v("local_map_ratio", local_map_ratio, "");
    v("local_map_radius_th", local_map_radius_th, "");
    v("view_cos_narrow", view_cos_narrow, "");
    v("radius_narrow_px", radius_narrow_px, "px");
    v("radius_wide_px", radius_wide_px, "px");
    v("last_frame_radius_px", last_frame_radius_px, "px");
    v("last_frame_check_orientation", last_frame_check_orientation, "");
    v("fuse_radius_px", fuse_radius_px, "px");
    v("fuse_chi2", fuse_chi2, "");
    v("triangulation_ratio", triangulation_ratio, "");
    v("triangulation_chi2", triangulation_chi2, "");
    v("triangulation_epipole_min_px", triangulation_epipole_min_px, "px");
    v("triangulation_check_orientation", triangulation_check_orientation, "");
    v("brute_force_ratio", brute_force_ratio, "");
    v("brute_force_check_orientation", brute_force_check_orientation, "");
  }

  /// Throws evp::ConfigError on out-of-range values (distances outside 0..256, ratios
  /// outside (0, 1], non-positive radii or chi2 gates, rotation_bins < 1).
  void Check() const;
};

}  // namespace evp::slam
