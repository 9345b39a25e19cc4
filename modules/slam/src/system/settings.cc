#include "evp/slam/system/settings.h"

#include <opencv2/core/persistence.hpp>

#include <fstream>
#include <sstream>

namespace evp::slam {
namespace {

bool StartsWith(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

std::string FirstLine(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open");
  std::string line;
  std::getline(in, line);
  return line;
}

// Reads a number if the node exists; true if read.
template <class T>
bool ReadNumber(const cv::FileStorage& fs, const std::string& key, T* out) {
  const cv::FileNode n = fs[key];
  if (n.empty() || n.isNone()) return false;
  if (!n.isReal() && !n.isInt()) {
    throw ConfigError("ORB-SLAM settings: '" + key + "' is not a number");
  }
  *out = static_cast<T>(static_cast<double>(n));
  return true;
}

}  // namespace

std::string DetectSettingsFormat(const std::string& path) {
  const std::string first = FirstLine(path);
  if (StartsWith(first, "%YAML")) return "orbslam";
  if (StartsWith(first, "P0:") || StartsWith(first, "P0 ")) return "kitti_calib";
  return "evp";
}

// Every loader works on a copy: on error the caller's options are unchanged.
void LoadEvpSettings(const std::string& path, SlamOptions* options) {
  SlamOptions copy = *options;
  ReadOptions(LoadYamlFile(path), "", &copy);
  *options = copy;
}

void LoadEvpCamera(const std::string& path, CameraOptions* camera) {
  CameraOptions copy = *camera;
  ReadOptions(LoadYamlFile(path), "", &copy);
  *camera = copy;
}

void LoadOrbSlamSettings(const std::string& path, SlamOptions* out) {
  SlamOptions copy = *out;
  SlamOptions* options = &copy;
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw ConfigError(path + ": cannot open");
  } catch (const cv::Exception& e) {
    throw ConfigError(path + ": not an OpenCV YAML file: " + e.what());
  }
  try {
    // ORB-SLAM3 writes "Camera1.fx" and has Camera.type.
    const cv::FileNode type = fs["Camera.type"];
    if (!type.empty() && type.isString()) {
      const std::string t = type.string();
      if (t != "PinHole" && t != "Pinhole" && t != "pinhole") {
        throw ConfigError(path + ": Camera.type '" + t + "' is not supported (PinHole only)");
      }
    }
    std::string prefix = "Camera.";
    if (!fs["Camera1.fx"].empty()) prefix = "Camera1.";
    CameraOptions& c = options->camera;
    ReadNumber(fs, prefix + "fx", &c.fx);
    ReadNumber(fs, prefix + "fy", &c.fy);
    ReadNumber(fs, prefix + "cx", &c.cx);
    ReadNumber(fs, prefix + "cy", &c.cy);
    ReadNumber(fs, prefix + "k1", &c.k1);
    ReadNumber(fs, prefix + "k2", &c.k2);
    ReadNumber(fs, prefix + "p1", &c.p1);
    ReadNumber(fs, prefix + "p2", &c.p2);
    ReadNumber(fs, prefix + "k3", &c.k3);
    if (!ReadNumber(fs, "Camera.width", &c.width)) ReadNumber(fs, "Camera.w", &c.width);
    if (!ReadNumber(fs, "Camera.height", &c.height)) ReadNumber(fs, "Camera.h", &c.height);
    ReadNumber(fs, "Camera.fps", &c.fps);
    int rgb = -1;
    if (ReadNumber(fs, "Camera.RGB", &rgb)) c.colour = rgb ? "rgb" : "bgr";
    OrbOptions& o = options->orb;
    ReadNumber(fs, "ORBextractor.nFeatures", &o.num_features);
    ReadNumber(fs, "ORBextractor.scaleFactor", &o.scale_factor);
    ReadNumber(fs, "ORBextractor.nLevels", &o.num_levels);
    ReadNumber(fs, "ORBextractor.iniThFAST", &o.fast_threshold_initial);
    ReadNumber(fs, "ORBextractor.minThFAST", &o.fast_threshold_min);
  } catch (const cv::Exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
  options->Check();
  *out = copy;
}

void LoadKittiCalib(const std::string& path, CameraOptions* camera) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open");
  std::string line;
  while (std::getline(in, line)) {
    if (!StartsWith(line, "P0:")) continue;
    std::istringstream ss(line.substr(3));
    double p[12];
    for (double& x : p) {
      if (!(ss >> x)) throw ConfigError(path + ": P0 needs 12 numbers");
    }
    camera->fx = p[0];
    camera->cx = p[2];
    camera->fy = p[5];
    camera->cy = p[6];
    camera->k1 = camera->k2 = camera->p1 = camera->p2 = camera->k3 = 0.0;
    camera->fps = 10.0;
    return;
  }
  throw ConfigError(path + ": no P0 line");
}

void LoadSettings(const std::string& path, SlamOptions* options) {
  const std::string format = DetectSettingsFormat(path);
  if (format == "orbslam") {
    LoadOrbSlamSettings(path, options);
  } else if (format == "kitti_calib") {
    LoadKittiCalib(path, &options->camera);
  } else {
    LoadEvpSettings(path, options);
  }
}

}  // namespace evp::slam
