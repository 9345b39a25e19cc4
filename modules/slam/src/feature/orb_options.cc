#include "evp/slam/feature/orb_options.h"

#include <cmath>

namespace evp::slam {
namespace {
constexpr int kMaxFeatures = 100000;
constexpr int kMaxLevels = 32;
constexpr int kMaxPatchSize = 63;
}  // namespace

void OrbOptions::Check() const {
  EVP_CONFIG_CHECK(num_features >= 1 && num_features <= kMaxFeatures,
                   "orb num_features must be in 1..100000");
  EVP_CONFIG_CHECK(std::isfinite(scale_factor) && scale_factor > 1.0 && scale_factor <= 4.0,
                   "orb scale_factor must be in (1, 4]");
  EVP_CONFIG_CHECK(num_levels >= 1 && num_levels <= kMaxLevels, "orb num_levels must be in 1..32");
  EVP_CONFIG_CHECK(fast_threshold_initial >= 1 && fast_threshold_initial <= 254,
                   "orb fast_threshold_initial must be in 1..254");
  EVP_CONFIG_CHECK(fast_threshold_min >= 1 && fast_threshold_min <= fast_threshold_initial,
                   "orb fast_threshold_min must be in 1..fast_threshold_initial");
  EVP_CONFIG_CHECK(patch_size >= 7 && patch_size <= kMaxPatchSize && patch_size % 2 == 1,
                   "orb patch_size must be odd, in 7..63");
  EVP_CONFIG_CHECK(edge_threshold >= patch_size / 2 + 3 && edge_threshold <= 4 * patch_size,
                   "orb edge_threshold must be >= patch_size / 2 + 3 (and <= 4 patch sizes)");
  EVP_CONFIG_CHECK(cell_size_px >= 8 && cell_size_px <= 1000,
                   "orb cell_size_px must be in 8..1000");
  EVP_CONFIG_CHECK(blur_kernel_size >= 1 && blur_kernel_size % 2 == 1 && blur_kernel_size <= 31,
                   "orb blur_kernel_size must be odd, in 1..31");
  EVP_CONFIG_CHECK(std::isfinite(blur_sigma) && blur_sigma > 0.0 && blur_sigma <= 10.0,
                   "orb blur_sigma must be in (0, 10]");
}

}  // namespace evp::slam
