#pragma once
/// A generated ground texture for when no real imagery is available (a fresh clone without
/// ../shared/data): multi-scale value noise (soil and vegetation patches down to pixel grain)
/// with crop-row stripes, deterministic for a seed.

#include <cstdint>
#include <opencv2/core.hpp>

namespace evp::render {

/// Parameters of the procedural texture. Sizes in texture pixels; the ground size follows from
/// GroundOptions::metres_per_px.
struct ProceduralTextureOptions {
  int size_px = 2048;            ///< width and height of the (square) texture, px
  uint64_t seed = 1;             ///< random seed: same seed, same texture
  int octaves = 8;               ///< noise octaves, coarsest cell = size_px / 2
  double persistence = 0.6;      ///< amplitude ratio between successive (finer) octaves
  double row_spacing_px = 38.0;  ///< crop-row period, px (0.75 m at 2 cm/px); 0 = no rows
  double row_contrast = 0.35;    ///< crop-row amplitude relative to the noise, 0..1
  double row_angle_deg = 0.0;    ///< row direction, degrees from the texture's x axis
  double noise_contrast_dn = 28.0;  ///< standard deviation of the soil noise, gray levels
  double clutter_per_kpx2 = 2.0; ///< small stones / weeds per 1000 px^2 (corner-rich detail)
  double clutter_contrast_dn = 45.0;  ///< largest brightness of a clutter blob, gray levels
  double clutter_max_radius_px = 5.0; ///< largest clutter blob radius, px

  template <class V>
  void Fields(V& v) {
    v("size_px", size_px, "px");
    v("seed", seed, "");
    v("octaves", octaves, "");
    v("persistence", persistence, "");
    v("row_spacing_px", row_spacing_px, "px");
    v("row_contrast", row_contrast, "");
    v("row_angle_deg", row_angle_deg, "deg");
    v("noise_contrast_dn", noise_contrast_dn, "DN");
    v("clutter_per_kpx2", clutter_per_kpx2, "1/kpx^2");
    v("clutter_contrast_dn", clutter_contrast_dn, "DN");
    v("clutter_max_radius_px", clutter_max_radius_px, "px");
  }
  /// Throws ConfigError on sizes or contrasts out of range.
  void Check() const;
};

/// Generates the texture: 8-bit, 1 channel (gray) or 3 channels (BGR, soil/vegetation tints).
cv::Mat MakeProceduralTexture(const ProceduralTextureOptions& options, bool color);

}  // namespace evp::render
