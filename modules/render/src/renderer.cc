#include "evp/render/renderer.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "evp/common/options.h"

namespace evp::render {

namespace {

// Rays with a homogeneous ground coordinate below this do not hit the ground (in front).
constexpr double kMinW = 1e-9;

uint64_t Mix(uint64_t a, uint64_t b) {
  uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x7F4A7C159E3779B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double f) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = qa.slerp(f, qb).toRotationMatrix();
  out.translation() = (1.0 - f) * a.translation() + f * b.translation();
  return out;
}

// Maps a normalized camera ray (x, y, 1) to homogeneous ground (X, Y, W) on z = 0; W > 0 means
// the ray hits the ground in front of the camera.
Eigen::Matrix3d GroundFromRay(const Eigen::Isometry3d& world_from_camera) {
  const Eigen::Isometry3d cam_from_world = world_from_camera.inverse();
  Eigen::Matrix3d g;
  g.col(0) = cam_from_world.linear().col(0);
  g.col(1) = cam_from_world.linear().col(1);
  g.col(2) = cam_from_world.translation();
  if (std::abs(g.determinant()) < 1e-12) return Eigen::Matrix3d::Zero();  // camera in the plane
  return g.inverse();
}

// Level-L pixel from level-0 pixel: cv::pyrDown centres its kernel on source pixel 2i, so pixel i
// of level L sits at pixel i * 2^L of level 0.
Eigen::Matrix3d LevelFromBase(int level) {
  const double s = 1.0 / double(1 << level);
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(0, 0) = m(1, 1) = s;
  return m;
}

}  // namespace

void RenderOptions::Check() const {
  camera.Check();
  EVP_CONFIG_CHECK(std::isfinite(gain) && gain > 0.0 && gain <= 100.0,
                   "render.gain must be in (0, 100]");
  EVP_CONFIG_CHECK(std::isfinite(offset) && std::abs(offset) <= 255.0,
                   "render.offset must be in [-255, 255] DN");
  EVP_CONFIG_CHECK(std::isfinite(noise_sigma) && noise_sigma >= 0.0 && noise_sigma <= 128.0,
                   "render.noise_sigma must be in [0, 128] DN");
  EVP_CONFIG_CHECK(std::isfinite(vignetting) && vignetting >= 0.0 && vignetting < 1.0,
                   "render.vignetting must be in [0, 1)");
  EVP_CONFIG_CHECK(motion_blur_max_samples >= 1 && motion_blur_max_samples <= 256,
                   "render.motion_blur_max_samples must be in [1, 256]");
  EVP_CONFIG_CHECK(std::isfinite(motion_blur_px_per_sample) && motion_blur_px_per_sample > 0.0,
                   "render.motion_blur_px_per_sample must be > 0 px");
  EVP_CONFIG_CHECK(std::isfinite(lod_bias) && std::abs(lod_bias) <= 8.0,
                   "render.lod_bias must be in [-8, 8]");
  EVP_CONFIG_CHECK(sky_value >= 0 && sky_value <= 255, "render.sky_value must be 0..255");
}

Renderer::Renderer(std::shared_ptr<const GroundTexture> ground, const RenderOptions& options)
    : ground_(std::move(ground)), options_(options) {
  options_.Check();
  if (!ground_) throw ConfigError("renderer: no ground texture");
  const CameraIntrinsics& c = options_.camera;
  Eigen::Matrix3d k;
  k << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
  k_inv_ = k.inverse();

  // Undistorted normalized coordinates of every pixel (the inverse of the distortion).
  std::vector<cv::Point2f> pixels;
  pixels.reserve(std::size_t(c.width) * c.height);
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) pixels.emplace_back(float(u), float(v));
  std::vector<cv::Point2f> rays;
  if (c.HasDistortion()) {
    const cv::Matx33d kcv(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
    const cv::Vec<double, 5> dist(c.k1, c.k2, c.p1, c.p2, c.k3);
    cv::undistortPoints(
        pixels, rays, kcv, dist, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-10));
  } else {
    rays.reserve(pixels.size());
    for (const auto& p : pixels)
      rays.emplace_back(float((p.x - c.cx) / c.fx), float((p.y - c.cy) / c.fy));
  }
  rays_ = cv::Mat(c.height, c.width, CV_32FC2);
  std::copy(rays.begin(), rays.end(), rays_.ptr<cv::Point2f>(0));

  if (options_.vignetting > 0.0) {
    cv::Mat v(c.height, c.width, CV_32F);
    const double rc2 = std::max(c.cx * c.cx, (c.width - 1 - c.cx) * (c.width - 1 - c.cx)) +
                       std::max(c.cy * c.cy, (c.height - 1 - c.cy) * (c.height - 1 - c.cy));
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        const double r2 = (x - c.cx) * (x - c.cx) + (y - c.cy) * (y - c.cy);
        v.at<float>(y, x) = float(1.0 - options_.vignetting * r2 / rc2);
      }
    const int ch = ground_->levels().front().channels();
    if (ch == 1) {
      vignette_ = v;
    } else {
      std::vector<cv::Mat> planes(ch, v);
      cv::merge(planes, vignette_);
    }
  }
}

bool Renderer::Project(const Eigen::Isometry3d& world_from_camera,
                       const Eigen::Vector3d& point_in_world, Eigen::Vector2d* px) const {
  return options_.camera.Project(world_from_camera.inverse() * point_in_world, px);
}

double Renderer::Minification(const Eigen::Isometry3d& world_from_camera) const {
  const Eigen::Matrix3d h =
      ground_->texture_from_ground() * GroundFromRay(world_from_camera) * k_inv_;
  const Eigen::Vector3d p(options_.camera.cx, options_.camera.cy, 1.0);
  const Eigen::Vector3d q = h * p;
  if (!((GroundFromRay(world_from_camera) * k_inv_ * p)(2) > kMinW)) return 0.0;
  // Jacobian of (q1/q3, q2/q3) with respect to the pixel.
  Eigen::Matrix2d j;
  for (int c = 0; c < 2; ++c) {
    j(0, c) = (h(0, c) * q(2) - q(0) * h(2, c)) / (q(2) * q(2));
    j(1, c) = (h(1, c) * q(2) - q(1) * h(2, c)) / (q(2) * q(2));
  }
  return std::sqrt(std::abs(j.determinant()));
}

double Renderer::ImageMotionPx(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) const {
  const CameraIntrinsics& c = options_.camera;
  const Eigen::Matrix3d ground_from_ray = GroundFromRay(a);
  const double us[5] = {0.0, double(c.width - 1), 0.0, double(c.width - 1), c.cx};
  const double vs[5] = {0.0, 0.0, double(c.height - 1), double(c.height - 1), c.cy};
  double worst = 0.0;
  for (int i = 0; i < 5; ++i) {
    const cv::Point2f r = rays_.at<cv::Point2f>(int(vs[i]), int(us[i]));
    const Eigen::Vector3d g = ground_from_ray * Eigen::Vector3d(r.x, r.y, 1.0);
    if (!(g.z() > kMinW)) continue;
    Eigen::Vector2d pa, pb;
    const Eigen::Vector3d p(g.x() / g.z(), g.y() / g.z(), 0.0);
    if (Project(a, p, &pa) && Project(b, p, &pb)) worst = std::max(worst, (pa - pb).norm());
  }
  return worst;
}

namespace {

// Folds a texture coordinate into [-0.5, n - 0.5] as cv::BORDER_WRAP / BORDER_REFLECT would.
inline float Wrap(double u, int n) { return float(u - n * std::floor((u + 0.5) / n)); }
inline float Reflect(double u, int n) {
  double m = std::fmod(u + 0.5, 2.0 * n);
  if (m < 0) m += 2.0 * n;
  if (m >= n) m = 2.0 * n - m;
  return float(m - 0.5);
}

}  // namespace

void Renderer::WarpLevel(const Eigen::Matrix3d& texture_from_ray, int level, bool all_rays_hit,
                         cv::Mat* out) {
  const CameraIntrinsics& c = options_.camera;
  const cv::Mat& src = ground_->levels()[level];
  const Eigen::Matrix3d h = LevelFromBase(level) * texture_from_ray;
  const cv::Scalar border = cv::Scalar::all(ground_->border_value());
  if (all_rays_hit && !c.HasDistortion() && !ground_->tiled_levels().empty()) {
    // Wrap: shift the view by whole tiles so its centre lies in the first tile, then warp the
    // pre-tiled level if the footprint fits in it.
    const Eigen::Matrix3d m0 = h * k_inv_;
    const Eigen::Vector2d centre = (m0 * Eigen::Vector3d(c.cx, c.cy, 1.0)).hnormalized();
    Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
    shift(0, 2) = GroundTexture::kWrapMarginPx - src.cols * std::floor(centre.x() / src.cols);
    shift(1, 2) = GroundTexture::kWrapMarginPx - src.rows * std::floor(centre.y() / src.rows);
    const Eigen::Matrix3d m = shift * m0;
    const cv::Mat& tiled = ground_->tiled_levels()[level];
    bool inside = true;
    for (double u : {-0.5, c.width - 0.5})
      for (double v : {-0.5, c.height - 0.5}) {
        const Eigen::Vector2d q = (m * Eigen::Vector3d(u, v, 1.0)).hnormalized();
        inside = inside && q.x() >= 0.0 && q.y() >= 0.0 && q.x() <= tiled.cols - 1.0 &&
                 q.y() <= tiled.rows - 1.0;
      }
    if (inside) {
      cv::Matx33d mcv;
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) mcv(r, k) = m(r, k);
      cv::warpPerspective(tiled, *out, mcv, cv::Size(c.width, c.height),
                          cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_WRAP, border);
      return;
    }
  }
  if (all_rays_hit && !c.HasDistortion()) {
    // One homography. cv::warpPerspective is fastest when every lookup lies inside the texture
    // (the footprint is a convex quadrilateral: checking its corners is enough).
    const Eigen::Matrix3d m = h * k_inv_;
    bool inside = true;
    for (double u : {-0.5, c.width - 0.5})
      for (double v : {-0.5, c.height - 0.5}) {
        const Eigen::Vector2d q = (m * Eigen::Vector3d(u, v, 1.0)).hnormalized();
        inside = inside && q.x() >= 0.0 && q.y() >= 0.0 && q.x() <= src.cols - 1.0 &&
                 q.y() <= src.rows - 1.0;
      }
    if (inside || ground_->border_mode() == cv::BORDER_CONSTANT) {
      cv::Matx33d mcv;
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) mcv(r, k) = m(r, k);
      cv::warpPerspective(src, *out, mcv, cv::Size(c.width, c.height),
                          cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, ground_->border_mode(), border);
      return;
    }
  }
  // Per-pixel maps: distortion, rays missing the ground, or lookups outside the texture (folded
  // into it for wrap / reflect, so that cv::remap stays on its fast in-bounds path). Wrap uses
  // the pre-tiled level with the view shifted into its first tile, so folding is rare.
  map_x_.create(c.height, c.width, CV_32F);
  map_y_.create(c.height, c.width, CV_32F);
  miss_.create(c.height, c.width, CV_8U);
  const int mode = ground_->border_mode();
  const bool wrap = mode == cv::BORDER_WRAP && !ground_->tiled_levels().empty();
  const cv::Mat& lookup = wrap ? ground_->tiled_levels()[level] : ground_->padded_levels()[level];
  const int w = src.cols, hgt = src.rows;
  const double margin = wrap ? GroundTexture::kWrapMarginPx : GroundTexture::kPadPx;
  Eigen::Matrix3d hs = h;
  if (wrap) {
    const cv::Point2f r0 = rays_.at<cv::Point2f>(c.height / 2, c.width / 2);
    const Eigen::Vector2d centre = (h * Eigen::Vector3d(r0.x, r0.y, 1.0)).hnormalized();
    Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
    shift(0, 2) = -w * std::floor(centre.x() / w);
    shift(1, 2) = -hgt * std::floor(centre.y() / hgt);
    hs = shift * h;
  }
  // Coordinates (before adding the margin) that need no folding.
  const double lo_u = -margin, hi_u = w - 1 + margin, lo_v = -margin, hi_v = hgt - 1 + margin;
  bool any_miss = false;
  for (int y = 0; y < c.height; ++y) {
    const cv::Point2f* r = rays_.ptr<cv::Point2f>(y);
    float* mx = map_x_.ptr<float>(y);
    float* my = map_y_.ptr<float>(y);
    uint8_t* miss = miss_.ptr<uint8_t>(y);
    for (int x = 0; x < c.width; ++x) {
      const double rx = r[x].x, ry = r[x].y;
      const double wz = hs(2, 0) * rx + hs(2, 1) * ry + hs(2, 2);
      if (!(wz > kMinW)) {
        mx[x] = my[x] = 0.0f;
        miss[x] = 255;
        any_miss = true;
        continue;
      }
      double u = (hs(0, 0) * rx + hs(0, 1) * ry + hs(0, 2)) / wz;
      double v = (hs(1, 0) * rx + hs(1, 1) * ry + hs(1, 2)) / wz;
      if (u < lo_u || u > hi_u) {
        u = mode == cv::BORDER_WRAP ? Wrap(u, w) : mode == cv::BORDER_REFLECT ? Reflect(u, w) : u;
      }
      if (v < lo_v || v > hi_v) {
        v = mode == cv::BORDER_WRAP      ? Wrap(v, hgt)
            : mode == cv::BORDER_REFLECT ? Reflect(v, hgt)
                                         : v;
      }
      mx[x] = float(u + margin);
      my[x] = float(v + margin);
      miss[x] = 0;
    }
  }
  cv::remap(lookup, *out, map_x_, map_y_, cv::INTER_LINEAR,
            mode == cv::BORDER_CONSTANT ? cv::BORDER_CONSTANT : cv::BORDER_REPLICATE, border);
  if (any_miss) out->setTo(cv::Scalar::all(options_.sky_value), miss_);
}

void Renderer::Warp(const Eigen::Isometry3d& world_from_camera, cv::Mat* out) {
  const CameraIntrinsics& c = options_.camera;
  const Eigen::Matrix3d ground_from_ray = GroundFromRay(world_from_camera);
  const Eigen::Matrix3d texture_from_ray = ground_->texture_from_ground() * ground_from_ray;
  // The horizon is a straight line in undistorted coordinates: if the four corner rays hit the
  // ground, every ray does (rays of a distorted image are checked per pixel anyway).
  bool fast = !ground_from_ray.isZero();
  const Eigen::Matrix3d m = ground_from_ray * k_inv_;
  for (double u : {-0.5, c.width - 0.5})
    for (double v : {-0.5, c.height - 0.5})
      if (!((m * Eigen::Vector3d(u, v, 1.0)).z() > kMinW)) fast = false;

  const int top = int(ground_->levels().size()) - 1;
  double lod = 0.0;
  if (options_.antialias) {
    const double s = Minification(world_from_camera);
    if (s > 0.0) lod = std::clamp(std::log2(s) + options_.lod_bias, 0.0, double(top));
  }
  const int l0 = int(std::floor(lod));
  const double f = lod - l0;
  if (!options_.mip_blend || f < 1e-3 || l0 >= top) {
    WarpLevel(texture_from_ray, f > 0.5 && !options_.mip_blend ? std::min(l0 + 1, top) : l0, fast,
              out);
    return;
  }
  WarpLevel(texture_from_ray, l0, fast, &blend_a_);
  WarpLevel(texture_from_ray, l0 + 1, fast, &blend_b_);
  cv::addWeighted(blend_a_, 1.0 - f, blend_b_, f, 0.0, *out);
}

cv::Mat Renderer::RenderGeometry(const Eigen::Isometry3d& world_from_camera) {
  cv::Mat out;
  Warp(world_from_camera, &out);
  return out;
}

cv::Mat Renderer::Render(const RenderRequest& request) {
  int samples = 1;
  if (request.has_exposure && options_.motion_blur) {
    const double motion =
        ImageMotionPx(request.world_from_camera_open, request.world_from_camera_close);
    samples = std::clamp(int(std::ceil(motion / options_.motion_blur_px_per_sample)), 1,
                         options_.motion_blur_max_samples);
  }
  cv::Mat image;
  const double gain = options_.gain * request.gain;
  const bool effects =
      gain != 1.0 || options_.offset != 0.0 || options_.noise_sigma > 0.0 || !vignette_.empty();
  if (samples == 1) {
    Warp(request.world_from_camera, &image);
    if (!effects) return image;
    image.convertTo(accum_, CV_32F, gain, 0.0);
  } else {
    cv::Mat sample;
    for (int k = 0; k < samples; ++k) {
      Warp(Interpolate(request.world_from_camera_open, request.world_from_camera_close,
                       (k + 0.5) / samples),
           &sample);
      if (k == 0) accum_ = cv::Mat::zeros(sample.size(), CV_32FC(sample.channels()));
      cv::accumulate(sample, accum_);
    }
    accum_ *= gain / samples;
  }
  if (!vignette_.empty()) cv::multiply(accum_, vignette_, accum_);
  if (options_.offset != 0.0) accum_ += cv::Scalar::all(options_.offset);
  if (options_.noise_sigma > 0.0) {
    noise_.create(accum_.size(), accum_.type());
    cv::RNG rng(Mix(options_.seed, request.frame_index));
    rng.fill(noise_, cv::RNG::NORMAL, 0.0, options_.noise_sigma);
    accum_ += noise_;
  }
  accum_.convertTo(image, CV_8U);
  return image;
}

}  // namespace evp::render
