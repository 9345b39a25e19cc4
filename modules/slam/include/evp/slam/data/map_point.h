#pragma once
/// A 3D landmark. Owned by the Map; changed only through Map methods.

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <map>

#include "evp/slam/data/ids.h"

namespace evp::slam {

struct MapPoint {
  MapPointId id;
  Eigen::Vector3d position_in_world = Eigen::Vector3d::Zero();
  /// Keyframe -> index of the keypoint observing this point in it.
  std::map<KeyFrameId, int> observations;
  /// Descriptor with the least median distance to every observation's descriptor (1 x 32).
  cv::Mat descriptor;
  /// Mean viewing direction (unit, world frame).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  /// Scale-invariance distance range, metres (map units).
  double min_distance = 0, max_distance = 0;
  KeyFrameId first_keyframe;
  KeyFrameId reference_keyframe;
  /// Times the point was predicted visible in a tracked frame / actually matched there.
  int visible = 1;
  int found = 1;

  double FoundRatio() const { return static_cast<double>(found) / std::max(visible, 1); }
  int NumObservations() const { return static_cast<int>(observations.size()); }
};

}  // namespace evp::slam
