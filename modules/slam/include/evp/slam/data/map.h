#pragma once
/// The map: the single owner of keyframes and map points, and the keeper of the invariants
/// between them (observations both ways, covisibility weights, spanning tree).
///
/// Not thread-safe by itself: whoever shares a Map guards it with mutex() (the Slam system
/// does: the mapping step writes under it; the tracker copies what it needs under it).

#include <Eigen/Geometry>

#include <functional>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "evp/slam/data/keyframe.h"
#include "evp/slam/data/map_point.h"

namespace evp::slam {

class Map {
 public:
  /// Minimum shared points for a covisibility edge (ORB-SLAM: 15).
  explicit Map(int covisibility_min_shared = 15) : min_shared_(covisibility_min_shared) {}

  /// Takes ownership; assigns and returns a new id. The first keyframe becomes the tree root.
  KeyFrameId AddKeyFrame(std::unique_ptr<KeyFrame> keyframe);
  /// Creates a point (no observations yet) and returns its id.
  MapPointId AddMapPoint(const Eigen::Vector3d& position_in_world, KeyFrameId reference);

  /// Records that keypoint `index` of keyframe `kf` observes point `mp` (both directions).
  void AddObservation(KeyFrameId kf, int index, MapPointId mp);
  /// Removes the observation of `mp` by `kf`. A point left with fewer than 2 observations is
  /// erased (unless `keep_point`).
  void EraseObservation(KeyFrameId kf, MapPointId mp, bool keep_point = false);
  /// Erases a point and every observation of it.
  void EraseMapPoint(MapPointId mp);
  /// Erases a keyframe: its observations, covisibility edges; reparents its children. Its
  /// pose relative to its parent is kept so that frames referring to it can still be resolved
  /// (ResolveCamFromWorld). Refuses (returns false) for the root keyframe.
  bool EraseKeyFrame(KeyFrameId kf);
  /// Merges `from` into `to`: observations of `from` move to `to` (unless the keyframe already
  /// sees `to`), counters are added, `from` is erased. Returns `to`.
  MapPointId ReplaceMapPoint(MapPointId from, MapPointId to);

  /// The point `id` became after fusions (itself if never replaced); invalid if erased.
  MapPointId Resolve(MapPointId id) const;

  /// Recomputes the covisibility edges of `kf` (and the reverse edges) from shared points;
  /// sets the parent of a keyframe without one to its best covisible.
  void UpdateConnections(KeyFrameId kf);
  /// Recomputes the distinctive descriptor of a point.
  void UpdateDescriptor(MapPointId mp);
  /// Recomputes the mean viewing direction and distance range of a point.
  void UpdateNormalAndDepth(MapPointId mp);
  /// Both of the above.
  void UpdatePoint(MapPointId mp) {
    UpdateDescriptor(mp);
    UpdateNormalAndDepth(mp);
  }

  /// Up to n covisible keyframes of `kf`, by decreasing weight.
  std::vector<KeyFrameId> BestCovisibles(KeyFrameId kf, int n) const;
  /// Number of points of `kf` observed by at least `min_observations` keyframes.
  int TrackedPoints(KeyFrameId kf, int min_observations) const;

  /// Pose of a keyframe, alive or erased (via its recorded parent chain); nullopt if unknown.
  bool ResolveCamFromWorld(KeyFrameId kf, Eigen::Isometry3d* cam_from_world) const;

  /// Applies a similarity to the whole map: points p -> s R p + t, poses accordingly, and to the
  /// recorded poses of erased keyframes. `new_from_old` maps old world coordinates to new ones.
  void Transform(double scale, const Eigen::Isometry3d& new_from_old);

  /// The keyframe a point moves with when keyframes are corrected: its reference keyframe, or
  /// its oldest observer when that one was erased; invalid for a point without observations.
  KeyFrameId AnchorKeyFrame(const MapPoint& point) const;

  /// Rescales the map after keyframe `anchor` only, along the keyframe chain (ids in increasing
  /// order, which is time order): each later keyframe's centre offset from the previous one is
  /// multiplied by scale_of(its id); a point moves with its reference keyframe (its first alive
  /// observer when that one is gone: AnchorKeyFrame), scaled about it; an erased keyframe's recorded offset from
  /// its parent is multiplied by scale_of(its id). Rotations do not change. Keyframes up to
  /// `anchor` and the points they hold stay where they are; with none, the first keyframe keeps
  /// its centre and the rest scale about it. scale_of must be positive.
  void ScaleAfter(KeyFrameId anchor, const std::function<double(KeyFrameId)>& scale_of);

  const KeyFrame* keyframe(KeyFrameId id) const;
  KeyFrame* mutable_keyframe(KeyFrameId id);
  const MapPoint* point(MapPointId id) const;
  MapPoint* mutable_point(MapPointId id);
  bool HasKeyFrame(KeyFrameId id) const { return keyframes_.count(id) > 0; }
  bool HasPoint(MapPointId id) const { return points_.count(id) > 0; }

  /// Ids in increasing order.
  std::vector<KeyFrameId> KeyFrameIds() const;
  std::vector<MapPointId> PointIds() const;
  const std::unordered_map<KeyFrameId, std::unique_ptr<KeyFrame>>& keyframes() const {
    return keyframes_;
  }
  const std::unordered_map<MapPointId, std::unique_ptr<MapPoint>>& points() const {
    return points_;
  }
  int NumKeyFrames() const { return static_cast<int>(keyframes_.size()); }
  int NumPoints() const { return static_cast<int>(points_.size()); }
  KeyFrameId root() const { return root_; }
  /// Next ids to be assigned (ids are never reused within one Map).
  KeyFrameId next_keyframe_id() const { return KeyFrameId(next_kf_); }

  /// Removes everything and restarts the id counters.
  void Clear();

  /// Changes the covisibility threshold (for edges computed from now on).
  void set_covisibility_min_shared(int n) { min_shared_ = n; }

  std::mutex& mutex() const { return mutex_; }

 private:
  struct Retired {
    KeyFrameId parent;
    Eigen::Isometry3d cam_from_parent;
  };
  void SortCovisibles(KeyFrame* kf);

  int min_shared_;
  int64_t next_kf_ = 0;
  int64_t next_mp_ = 0;
  KeyFrameId root_;
  std::unordered_map<KeyFrameId, std::unique_ptr<KeyFrame>> keyframes_;
  std::unordered_map<MapPointId, std::unique_ptr<MapPoint>> points_;
  std::unordered_map<KeyFrameId, Retired> retired_;
  std::unordered_map<MapPointId, MapPointId> replaced_;
  mutable std::mutex mutex_;
};

}  // namespace evp::slam
