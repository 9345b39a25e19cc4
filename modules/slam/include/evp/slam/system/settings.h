#pragma once
/// Loading SLAM settings: EVP YAML (SlamOptions, strict), the ORB-SLAM2/3 settings YAML
/// (OpenCV FileStorage, `Camera.fx`, `ORBextractor.nFeatures`, ...) and KITTI calib.txt.

#include <string>

#include "evp/slam/system/slam_options.h"

namespace evp::slam {

/// Every loader leaves its output unchanged when it throws.

/// Which format a settings file is in: "evp", "orbslam" or "kitti_calib".
std::string DetectSettingsFormat(const std::string& path);

/// Reads an EVP SLAM options file (every key optional, unknown keys are errors) on top of
/// `*options`, then checks. Throws evp::ConfigError.
void LoadEvpSettings(const std::string& path, SlamOptions* options);

/// Reads an ORB-SLAM2/3 settings file (%YAML:1.0, cv::FileStorage): Camera.fx/fy/cx/cy,
/// k1 k2 p1 p2 k3, width/height (Camera.width or Camera.w / Camera2... ignored), fps, RGB,
/// ORBextractor.nFeatures/scaleFactor/nLevels/iniThFAST/minThFAST. ORB-SLAM3's
/// "Camera1.fx" spelling is accepted. Keys absent keep their values. Throws evp::ConfigError on
/// an unreadable file, a wrong camera type (only pinhole) or a failed Check().
void LoadOrbSlamSettings(const std::string& path, SlamOptions* options);

/// Reads the camera of a KITTI calib.txt (line `P0: ...`: fx, cx, fy, cy from the 3x4 matrix,
/// no distortion). Image size is left as it is (the caller sets it from the images).
void LoadKittiCalib(const std::string& path, CameraOptions* camera);

/// Reads a camera-only EVP YAML (CameraOptions keys, as in a dataset's camera.yaml).
void LoadEvpCamera(const std::string& path, CameraOptions* camera);

/// Loads `path` in whichever format it is (DetectSettingsFormat).
void LoadSettings(const std::string& path, SlamOptions* options);

}  // namespace evp::slam
