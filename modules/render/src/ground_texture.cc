#include "evp/render/ground_texture.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "evp/common/log.h"
#include "evp/common/options.h"

namespace evp::render {

void GroundOptions::Check() const {
  EVP_CONFIG_CHECK(std::isfinite(metres_per_px) && metres_per_px > 0.0,
                   "ground.metres_per_px must be finite and > 0");
  EVP_CONFIG_CHECK(std::isfinite(width_m) && width_m >= 0.0,
                   "ground.width_m must be finite and >= 0 (0 = use metres_per_px)");
  EVP_CONFIG_CHECK(std::isfinite(centre_x_m) && std::isfinite(centre_y_m) && std::isfinite(yaw_deg),
                   "ground placement (centre_x_m, centre_y_m, yaw_deg) must be finite");
  EVP_CONFIG_CHECK(border == "reflect" || border == "wrap" || border == "constant",
                   "ground.border must be reflect, wrap or constant, not '" + border + "'");
  EVP_CONFIG_CHECK(border_value >= 0 && border_value <= 255, "ground.border_value must be 0..255");
  EVP_CONFIG_CHECK(max_pyramid_levels >= 0 && max_pyramid_levels <= 16,
                   "ground.max_pyramid_levels must be in [0, 16]");
  procedural.Check();
}

std::shared_ptr<const GroundTexture> GroundTexture::Load(const GroundOptions& options) {
  options.Check();
  if (!options.image_path.empty()) {
    cv::Mat image =
        cv::imread(options.image_path, (options.color ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE) |
                                           cv::IMREAD_IGNORE_ORIENTATION);
    if (!image.empty()) return Build(image, options, false, options.image_path);
    if (!options.fallback_to_procedural) {
      throw ConfigError("ground.image_path: cannot read '" + options.image_path + "'");
    }
    spdlog::warn("ground image '{}' not readable; using the procedural texture (seed {})",
                 options.image_path, options.procedural.seed);
  }
  return Build(MakeProceduralTexture(options.procedural, options.color), options, true,
               "procedural");
}

std::shared_ptr<const GroundTexture> GroundTexture::FromImage(const cv::Mat& image,
                                                              const GroundOptions& options) {
  options.Check();
  EVP_CONFIG_CHECK(
      !image.empty() && image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3),
      "ground image must be a non-empty 8-bit 1- or 3-channel image");
  cv::Mat converted;
  if (options.color && image.channels() == 1) {
    cv::cvtColor(image, converted, cv::COLOR_GRAY2BGR);
  } else if (!options.color && image.channels() == 3) {
    cv::cvtColor(image, converted, cv::COLOR_BGR2GRAY);
  } else {
    converted = image.clone();
  }
  return Build(converted, options, false, "image");
}

std::shared_ptr<const GroundTexture> GroundTexture::Build(cv::Mat image,
                                                          const GroundOptions& options,
                                                          bool procedural,
                                                          const std::string& name) {
  std::shared_ptr<GroundTexture> t(new GroundTexture());
  t->procedural_ = procedural;
  t->metres_per_px_ = options.width_m > 0.0 ? options.width_m / image.cols : options.metres_per_px;
  t->border_mode_ = options.border == "wrap"      ? cv::BORDER_WRAP
                    : options.border == "reflect" ? cv::BORDER_REFLECT
                                                  : cv::BORDER_CONSTANT;
  t->border_value_ = options.border_value;
  t->levels_.push_back(image);
  for (int l = 0; l < options.max_pyramid_levels; ++l) {
    const cv::Mat& prev = t->levels_.back();
    if (prev.cols < 32 || prev.rows < 32) break;
    cv::Mat next;
    cv::pyrDown(prev, next);
    t->levels_.push_back(next);
  }
  for (cv::Mat& level : t->levels_) {
    cv::Mat padded;
    cv::copyMakeBorder(level, padded, kPadPx, kPadPx, kPadPx, kPadPx, t->border_mode_,
                       cv::Scalar::all(t->border_value_));
    t->padded_levels_.push_back(padded);
    // The level itself becomes a view into its padded copy (one copy in memory). OpenCV's warps
    // keep to a view's bounds.
    level = padded(cv::Rect(kPadPx, kPadPx, level.cols, level.rows));
    if (t->border_mode_ == cv::BORDER_WRAP) {
      const int m = kWrapMarginPx;
      const int nx = 2 * ((m + level.cols - 1) / level.cols) + 1;
      const int ny = 2 * ((m + level.rows - 1) / level.rows) + 1;
      cv::Mat tiles;
      cv::repeat(level, ny, nx, tiles);
      const int x0 = (nx / 2) * level.cols - m, y0 = (ny / 2) * level.rows - m;
      t->tiled_levels_.push_back(
          tiles(cv::Rect(x0, y0, level.cols + 2 * m, level.rows + 2 * m)).clone());
    }
  }
  // ground = centre + R(yaw) * diag(m, -m) * (uv - uv_centre)
  const double m = t->metres_per_px_;
  const double yaw = options.yaw_deg * M_PI / 180.0;
  Eigen::Matrix2d rot = Eigen::Rotation2Dd(yaw).toRotationMatrix();
  Eigen::Matrix2d lin = rot * Eigen::Vector2d(m, -m).asDiagonal();
  const Eigen::Vector2d uv_centre(0.5 * (image.cols - 1), 0.5 * (image.rows - 1));
  const Eigen::Vector2d centre(options.centre_x_m, options.centre_y_m);
  Eigen::Matrix3d g = Eigen::Matrix3d::Identity();
  g.topLeftCorner<2, 2>() = lin;
  g.topRightCorner<2, 1>() = centre - lin * uv_centre;
  t->ground_from_texture_ = g;
  t->texture_from_ground_ = g.inverse();
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s %dx%d px, %.4g m/px (%.1f x %.1f m), %zu levels",
                name.c_str(), image.cols, image.rows, m, image.cols * m, image.rows * m,
                t->levels_.size());
  t->description_ = buf;
  return t;
}

Eigen::Vector2d GroundTexture::GroundFromTexture(const Eigen::Vector2d& uv) const {
  return (ground_from_texture_ * uv.homogeneous()).hnormalized();
}

Eigen::Vector2d GroundTexture::TextureFromGround(const Eigen::Vector2d& xy) const {
  return (texture_from_ground_ * xy.homogeneous()).hnormalized();
}

}  // namespace evp::render
