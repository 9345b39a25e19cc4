#pragma once
/// The ground under the camera: an image lying flat on the world plane z = 0 (ENU), with its
/// ground size and placement, kept as an image pyramid so minified views do not alias.

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "evp/render/procedural_texture.h"

namespace evp::render {

/// Where the ground image comes from and where it lies.
///
/// Placement: the image centre lies at (centre_x_m, centre_y_m) on z = 0; with yaw_deg = 0 the
/// image's right axis (+u) points east (+x) and its top points north (+y), i.e. the image is a
/// map seen from above. yaw_deg rotates it counter-clockwise about the vertical.
/// The image is read with cv::IMREAD_IGNORE_ORIENTATION: the stored pixel grid is used as it is
/// (the EXIF rotation of the aerial photos is ignored; the placement yaw does any rotation).
struct GroundOptions {
  std::string image_path = "";         ///< ground image (jpg/png...); "" = procedural texture
  bool fallback_to_procedural = true;  ///< image_path unreadable: procedural (warns) or error
  double metres_per_px = 0.02;         ///< ground sample distance of the image, m/px
  double width_m = 0.0;            ///< ground width of the image, m; > 0 overrides metres_per_px
  double centre_x_m = 0.0;         ///< world x (east) of the image centre, m
  double centre_y_m = 0.0;         ///< world y (north) of the image centre, m
  double yaw_deg = 0.0;            ///< counter-clockwise rotation of the image on the ground, deg
  std::string border = "reflect";  ///< outside the image: reflect | wrap (tiling) | constant
  int border_value = 128;          ///< gray level outside the image when border = constant
  bool color = false;              ///< keep BGR (true) or convert to 8-bit gray (false)
  int max_pyramid_levels = 8;      ///< pyramid levels kept above the full image
  ProceduralTextureOptions procedural;  ///< the generated texture (used without an image)

  template <class V>
  void Fields(V& v) {
    v("image_path", image_path, "");
    v("fallback_to_procedural", fallback_to_procedural, "");
    v("metres_per_px", metres_per_px, "m/px");
    v("width_m", width_m, "m");
    v("centre_x_m", centre_x_m, "m");
    v("centre_y_m", centre_y_m, "m");
    v("yaw_deg", yaw_deg, "deg");
    v("border", border, "reflect|wrap|constant");
    v("border_value", border_value, "gray level");
    v("color", color, "");
    v("max_pyramid_levels", max_pyramid_levels, "");
    v("procedural", procedural, "");
  }
  /// Throws ConfigError on a non-positive scale, an unknown border, etc.
  void Check() const;
};

/// An immutable ground texture with its pyramid and its ground<->texture mapping. Share one
/// between renderers with shared_ptr<const GroundTexture>; safe to read from any thread.
class GroundTexture {
 public:
  /// Loads options.image_path (or generates the procedural texture). Throws ConfigError if the
  /// options are bad, or the image cannot be read and fallback_to_procedural is false.
  static std::shared_ptr<const GroundTexture> Load(const GroundOptions& options);

  /// Uses `image` (8-bit, 1 or 3 channels; converted as options.color says) instead of reading
  /// options.image_path.
  static std::shared_ptr<const GroundTexture> FromImage(const cv::Mat& image,
                                                        const GroundOptions& options);

  /// Pyramid: level 0 the full image, level L half the size of level L-1 (cv::pyrDown).
  const std::vector<cv::Mat>& levels() const { return levels_; }
  /// The levels with kPadPx pixels of border (per border mode) on every side, so bilinear
  /// lookups of coordinates folded into the image (wrap, reflect) never leave the array.
  const std::vector<cv::Mat>& padded_levels() const { return padded_levels_; }
  static constexpr int kPadPx = 2;
  /// border = wrap only (else empty): each level surrounded by kWrapMarginPx of repeated tiles,
  /// so a view whose centre is shifted into the first tile is one in-bounds warp.
  const std::vector<cv::Mat>& tiled_levels() const { return tiled_levels_; }
  static constexpr int kWrapMarginPx = 1024;
  /// Full-resolution size, px.
  cv::Size size() const { return levels_.front().size(); }
  /// Metres per texture pixel at level 0.
  double metres_per_px() const { return metres_per_px_; }
  /// Maps ground (x, y, 1) on z = 0 to homogeneous level-0 texture pixels (u, v, 1).
  const Eigen::Matrix3d& texture_from_ground() const { return texture_from_ground_; }
  /// Level-0 pixel (u, v) -> ground point (x, y) in metres.
  Eigen::Vector2d GroundFromTexture(const Eigen::Vector2d& uv) const;
  /// Ground point (x, y) -> level-0 pixel (u, v).
  Eigen::Vector2d TextureFromGround(const Eigen::Vector2d& xy) const;
  /// cv::BORDER_* for sampling outside the image, and the constant value for BORDER_CONSTANT.
  int border_mode() const { return border_mode_; }
  int border_value() const { return border_value_; }
  /// True if the texture was generated rather than read from a file.
  bool procedural() const { return procedural_; }
  /// "file.jpg 4608x3456 px, 0.035 m/px (161.3 x 121.0 m)" or "procedural ...".
  const std::string& description() const { return description_; }

 private:
  GroundTexture() = default;
  static std::shared_ptr<const GroundTexture> Build(cv::Mat image, const GroundOptions& options,
                                                    bool procedural, const std::string& name);

  std::vector<cv::Mat> levels_;
  std::vector<cv::Mat> padded_levels_;
  std::vector<cv::Mat> tiled_levels_;
  double metres_per_px_ = 0.0;
  Eigen::Matrix3d texture_from_ground_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d ground_from_texture_ = Eigen::Matrix3d::Identity();
  int border_mode_ = 0;
  int border_value_ = 0;
  bool procedural_ = false;
  std::string description_;
};

}  // namespace evp::render
