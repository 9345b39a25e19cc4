#include "evp/slam/module/map_cleaner.h"

namespace evp::slam {
namespace {

bool IsRedundant(const Map& map, const KeyFrame& kf, const CullingOptions& o) {
  int points = 0, redundant = 0;
  for (std::size_t i = 0; i < kf.points.size(); ++i) {
    const MapPoint* mp = map.point(kf.points[i]);
    if (!mp) continue;
    ++points;
    if (mp->NumObservations() <= o.redundant_observers) continue;
    const int level = kf.features->keypoint(static_cast<int>(i)).octave;
    int observers = 0;
    for (const auto& [other_id, index] : mp->observations) {
      if (other_id == kf.id) continue;
      const KeyFrame* other = map.keyframe(other_id);
      if (!other) continue;
      if (other->features->keypoint(index).octave <= level + 1) ++observers;
      if (observers >= o.redundant_observers) break;
    }
    if (observers >= o.redundant_observers) ++redundant;
  }
  return points > 0 && redundant > o.redundant_ratio * points;
}

}  // namespace

int CullRecentPoints(Map* map, std::vector<MapPointId>* recent, KeyFrameId current,
                     const CullingOptions& o) {
  int erased = 0;
  std::vector<MapPointId> keep;
  for (MapPointId id : *recent) {
    const MapPoint* mp = map->point(id);
    if (!mp) continue;
    const int64_t age = current.value - mp->first_keyframe.value;
    if (mp->FoundRatio() < o.min_found_ratio ||
        (age >= o.observation_grace_keyframes && mp->NumObservations() <= o.min_observations)) {
      map->EraseMapPoint(id);
      ++erased;
    } else if (age < o.recent_window_keyframes) {
      keep.push_back(id);
    }
  }
  recent->swap(keep);
  return erased;
}

std::vector<KeyFrameId> FindRedundantKeyFrames(const Map& map, KeyFrameId current,
                                               const CullingOptions& o) {
  std::vector<KeyFrameId> out;
  const KeyFrame* kf = map.keyframe(current);
  if (!kf) return out;
  for (KeyFrameId id : kf->ordered_covisibles) {
    if (id == map.root() || id == current) continue;
    const KeyFrame* other = map.keyframe(id);
    if (other && IsRedundant(map, *other, o)) out.push_back(id);
  }
  return out;
}

int CullRedundantKeyFrames(Map* map, KeyFrameId current, const CullingOptions& o) {
  int erased = 0;
  for (KeyFrameId id : FindRedundantKeyFrames(*map, current, o)) {
    const KeyFrame* kf = map->keyframe(id);
    if (!kf || !IsRedundant(*map, *kf, o)) continue;
    if (map->EraseKeyFrame(id)) ++erased;
  }
  return erased;
}

}  // namespace evp::slam
