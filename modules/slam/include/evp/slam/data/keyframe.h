#pragma once
/// A keyframe: a frame kept in the map, its observations and its place in the covisibility
/// graph and the spanning tree. Owned by the Map; changed only through Map methods.

#include <Eigen/Geometry>

#include <map>
#include <optional>
#include <set>
#include <vector>

#include "evp/slam/data/features.h"
#include "evp/slam/data/ids.h"
#include "evp/slam/optimize/gravity_prior.h"

namespace evp::slam {

struct KeyFrame {
  KeyFrameId id;
  FrameId frame_id;
  int64_t utime_us = 0;
  FeaturesPtr features;
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();
  /// Tilt prior from attitude telemetry (the frame's), used by bundle adjustment; not saved in
  /// map files.
  std::optional<GravityPrior> gravity;
  /// Map point observed by keypoint i (invalid = none).
  std::vector<MapPointId> points;
  /// Covisibility: keyframes sharing at least the minimum number of points, with the count.
  std::map<KeyFrameId, int> covisibility;
  /// The same keyframes sorted by decreasing weight (ties by id).
  std::vector<KeyFrameId> ordered_covisibles;
  /// Spanning tree.
  KeyFrameId parent;
  std::set<KeyFrameId> children;

  Eigen::Vector3d CenterInWorld() const { return cam_from_world.inverse().translation(); }
  /// Number of valid map points observed, counting only points with >= min_observations.
  int NumPoints() const {
    int n = 0;
    for (const auto& p : points) n += p.valid();
    return n;
  }
};

}  // namespace evp::slam
