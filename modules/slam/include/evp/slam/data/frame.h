#pragma once
/// A tracked image: its features, its pose estimate and which map point each keypoint matched.
/// Owned by the tracker (the current and the last frame); not part of the map.

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <vector>

#include "evp/slam/data/features.h"
#include "evp/slam/data/ids.h"
#include "evp/slam/optimize/gravity_prior.h"

namespace evp::slam {

/// One image as the tracker sees it.
struct Frame {
  FrameId id;
  int64_t utime_us = 0;
  FeaturesPtr features;
  /// Map point matched by keypoint i (invalid = none).
  std::vector<MapPointId> points;
  /// Keypoint i was rejected as an outlier by the last pose optimisation.
  std::vector<bool> outlier;
  /// Pose estimate, if any.
  std::optional<Eigen::Isometry3d> cam_from_world;
  /// Keyframe that shares most points with this frame.
  KeyFrameId reference_keyframe;
  /// Tilt prior from attitude telemetry at utime_us; set only while the map is gravity aligned.
  std::optional<GravityPrior> gravity;

  Frame() = default;
  Frame(FrameId frame_id, int64_t utime, FeaturesPtr f)
      : id(frame_id), utime_us(utime), features(std::move(f)),
        points(features->size()), outlier(features->size(), false) {}
  int size() const { return static_cast<int>(points.size()); }
  /// Matched keypoints that are not outliers.
  int NumTracked() const {
    int n = 0;
    for (int i = 0; i < size(); ++i) n += points[i].valid() && !outlier[i];
    return n;
  }
  /// Camera centre in the world frame (requires a pose).
  Eigen::Vector3d CenterInWorld() const { return cam_from_world->inverse().translation(); }
};

}  // namespace evp::slam
