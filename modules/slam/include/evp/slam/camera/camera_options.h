#pragma once
/// Camera options as they appear in camera.yaml of a dataset and in mission_cmd_t's
/// camera_config_t, and the factory that builds the SLAM camera model from them.

#include <memory>
#include <string>

#include "evp/common/options.h"
#include "evp/slam/camera/camera_model.h"

namespace evp::slam {

/// Pinhole + radial-tangential camera parameters (OpenCV order k1 k2 p1 p2 k3).
struct CameraOptions {
  int width = 640;              ///< image width, px
  int height = 480;             ///< image height, px
  double fx = 500.0;            ///< focal length x, px
  double fy = 500.0;            ///< focal length y, px
  double cx = 320.0;            ///< principal point x, px
  double cy = 240.0;            ///< principal point y, px
  double k1 = 0.0;              ///< radial distortion
  double k2 = 0.0;              ///< radial distortion
  double p1 = 0.0;              ///< tangential distortion
  double p2 = 0.0;              ///< tangential distortion
  double k3 = 0.0;              ///< radial distortion
  double fps = 30.0;            ///< frames per second the camera delivers, Hz
  std::string colour = "gray";  ///< pixel layout of incoming images: gray | bgr | rgb

  template <class V>
  void Fields(V& v) {
    v("width", width, "px");
    v("height", height, "px");
    v("fx", fx, "px");
    v("fy", fy, "px");
    v("cx", cx, "px");
    v("cy", cy, "px");
    v("k1", k1, "");
    v("k2", k2, "");
    v("p1", p1, "");
    v("p2", p2, "");
    v("k3", k3, "");
    v("fps", fps, "Hz");
    v("colour", colour, "gray | bgr | rgb");
  }

  /// Throws evp::ConfigError on a non-positive size, focal length or fps, a non-finite value,
  /// an unknown colour, or distortion so strong that the image border does not undistort to a
  /// sane region.
  void Check() const;
};

/// Builds the camera model described by `options` (calls options.Check(); throws
/// evp::ConfigError on invalid options).
std::unique_ptr<CameraModel> MakeCamera(const CameraOptions& options);

}  // namespace evp::slam
