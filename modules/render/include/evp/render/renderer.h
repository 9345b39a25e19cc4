#pragma once
/// Renders what a (downward-looking) pinhole camera sees of flat textured ground (z = 0 in the
/// world ENU frame): the plane-induced homography applied to a pyramid level of the ground
/// texture chosen by the ground-sample-distance ratio, then exposure gain, vignetting, motion
/// blur and sensor noise. Pure computation: no files, threads or LCM.

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>

#include "evp/render/camera_intrinsics.h"
#include "evp/render/ground_texture.h"

namespace evp::render {

/// How images are formed. Gray levels (DN) are 0..255.
struct RenderOptions {
  CameraIntrinsics camera;          ///< intrinsics and image size (distortion is applied)
  double gain = 1.0;                ///< exposure gain multiplying the ground radiance
  double offset = 0.0;              ///< brightness offset added after the gain, DN
  double noise_sigma = 0.0;         ///< standard deviation of additive Gaussian noise, DN
  double vignetting = 0.0;          ///< relative brightness lost at the image corners, [0, 1)
  bool motion_blur = true;          ///< average over the exposure when a request gives one
  int motion_blur_max_samples = 8;  ///< most poses averaged for one blurred image
  double motion_blur_px_per_sample = 1.0;  ///< image motion per extra sample, px
  bool antialias = true;                   ///< sample a pyramid level matched to the minification
  bool mip_blend = true;  ///< blend the two nearest levels (no popping with altitude)
  double lod_bias = 0.0;  ///< added to log2(minification): > 0 blurrier, < 0 sharper
  int sky_value = 0;      ///< gray level where a pixel's ray misses the ground
  uint64_t seed = 1;      ///< noise seed; with the frame index selects the noise

  template <class V>
  void Fields(V& v) {
    v("camera", camera, "");
    v("gain", gain, "");
    v("offset", offset, "DN");
    v("noise_sigma", noise_sigma, "DN");
    v("vignetting", vignetting, "fraction");
    v("motion_blur", motion_blur, "");
    v("motion_blur_max_samples", motion_blur_max_samples, "");
    v("motion_blur_px_per_sample", motion_blur_px_per_sample, "px");
    v("antialias", antialias, "");
    v("mip_blend", mip_blend, "");
    v("lod_bias", lod_bias, "log2");
    v("sky_value", sky_value, "DN");
    v("seed", seed, "");
  }
  /// Throws ConfigError on values out of range (and checks the camera).
  void Check() const;
};

/// One image to render.
struct RenderRequest {
  /// Camera pose at the capture time (the middle of the exposure).
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  /// If true (and RenderOptions::motion_blur), the image is the average over the exposure from
  /// world_from_camera_open to world_from_camera_close (poses interpolated, slerp).
  bool has_exposure = false;
  Eigen::Isometry3d world_from_camera_open = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d world_from_camera_close = Eigen::Isometry3d::Identity();
  double gain = 1.0;         ///< per-image exposure factor, multiplies RenderOptions::gain
  uint64_t frame_index = 0;  ///< selects the noise realisation: same index, same image
};

/// Renders views of one ground texture. Not thread-safe (scratch buffers): one per thread; the
/// texture may be shared.
class Renderer {
 public:
  /// Throws ConfigError if the options fail Check() or `ground` is null.
  Renderer(std::shared_ptr<const GroundTexture> ground, const RenderOptions& options);

  /// The image (8-bit, channels of the ground texture), camera.width x camera.height.
  cv::Mat Render(const RenderRequest& request);

  /// The view at one pose without any effect (gain 1, no blur, vignetting or noise).
  cv::Mat RenderGeometry(const Eigen::Isometry3d& world_from_camera);

  /// Projects a world point into the image (with distortion); false if behind the camera.
  bool Project(const Eigen::Isometry3d& world_from_camera, const Eigen::Vector3d& point_in_world,
               Eigen::Vector2d* px) const;

  /// Texture pixels (level 0) per image pixel at the principal point (sqrt of the area ratio);
  /// 0 if the optical axis misses the ground.
  double Minification(const Eigen::Isometry3d& world_from_camera) const;

  /// Image motion, px, between two poses (largest over the corners and centre).
  double ImageMotionPx(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) const;

  const RenderOptions& options() const { return options_; }
  const GroundTexture& ground() const { return *ground_; }

 private:
  void Warp(const Eigen::Isometry3d& world_from_camera, cv::Mat* out);
  void WarpLevel(const Eigen::Matrix3d& texture_from_ray, int level, bool all_rays_hit,
                 cv::Mat* out);

  std::shared_ptr<const GroundTexture> ground_;
  RenderOptions options_;
  Eigen::Matrix3d k_inv_;
  cv::Mat rays_;      // CV_32FC2 undistorted normalized coordinates of every pixel
  cv::Mat vignette_;  // CV_32FC(channels) brightness factor, empty without vignetting
  cv::Mat map_x_, map_y_, miss_, blend_a_, blend_b_, accum_, noise_;  // scratch
};

}  // namespace evp::render
