#include "evp/slam/match/matcher_options.h"

#include <cmath>

namespace evp::slam {
namespace {
constexpr int kMaxBits = 256;
bool Ratio(double r) { return std::isfinite(r) && r > 0.0 && r <= 1.0; }
bool Positive(double x) { return std::isfinite(x) && x > 0.0; }
}  // namespace

void MatcherOptions::Check() const {
  EVP_CONFIG_CHECK(th_high >= 0 && th_high <= kMaxBits, "matcher th_high must be in 0..256");
  EVP_CONFIG_CHECK(th_low >= 0 && th_low <= kMaxBits, "matcher th_low must be in 0..256");
  EVP_CONFIG_CHECK(rotation_bins >= 1 && rotation_bins <= 360,
                   "matcher rotation_bins must be in 1..360");
  EVP_CONFIG_CHECK(std::isfinite(rotation_min_bin_ratio) && rotation_min_bin_ratio >= 0.0 &&
                       rotation_min_bin_ratio <= 1.0,
                   "matcher rotation_min_bin_ratio must be in [0, 1]");
  EVP_CONFIG_CHECK(Ratio(init_ratio), "matcher init_ratio must be in (0, 1]");
  EVP_CONFIG_CHECK(Ratio(local_map_ratio), "matcher local_map_ratio must be in (0, 1]");
  EVP_CONFIG_CHECK(Ratio(triangulation_ratio), "matcher triangulation_ratio must be in (0, 1]");
  EVP_CONFIG_CHECK(Ratio(brute_force_ratio), "matcher brute_force_ratio must be in (0, 1]");
  EVP_CONFIG_CHECK(Positive(init_window_px), "matcher init_window_px must be > 0");
  EVP_CONFIG_CHECK(Positive(local_map_radius_th), "matcher local_map_radius_th must be > 0");
  EVP_CONFIG_CHECK(
      std::isfinite(view_cos_narrow) && view_cos_narrow >= -1.0 && view_cos_narrow <= 1.0,
      "matcher view_cos_narrow must be in [-1, 1]");
  EVP_CONFIG_CHECK(Positive(radius_narrow_px) && Positive(radius_wide_px),
                   "matcher radius_narrow_px and radius_wide_px must be > 0");
  EVP_CONFIG_CHECK(Positive(last_frame_radius_px), "matcher last_frame_radius_px must be > 0");
  EVP_CONFIG_CHECK(Positive(fuse_radius_px), "matcher fuse_radius_px must be > 0");
  EVP_CONFIG_CHECK(Positive(fuse_chi2), "matcher fuse_chi2 must be > 0");
  EVP_CONFIG_CHECK(Positive(triangulation_chi2), "matcher triangulation_chi2 must be > 0");
  EVP_CONFIG_CHECK(
      std::isfinite(triangulation_epipole_min_px) && triangulation_epipole_min_px >= 0.0,
      "matcher triangulation_epipole_min_px must be >= 0");
}

}  // namespace evp::slam
