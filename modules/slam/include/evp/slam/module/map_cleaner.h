#pragma once
/// Culling of map points seen in too few keyframes and of redundant keyframes
/// (ORB-SLAM's MapPointCulling and KeyFrameCulling).

#include <vector>

#include "evp/common/options.h"
#include "evp/slam/data/map.h"

namespace evp::slam {

struct CullingOptions {
  double min_found_ratio = 0.25;   ///< a recent point found in fewer of the frames predicting it is culled
  int min_observations = 2;        ///< a recent point seen by <= this many keyframes ...
  int observation_grace_keyframes = 2;  ///< ... once this many keyframes were made since its creation, is culled
  int recent_window_keyframes = 3;  ///< a point surviving this many keyframes leaves the recent list
  double redundant_ratio = 0.9;    ///< a keyframe whose points are this redundant is culled
  int redundant_observers = 3;     ///< redundant: seen by at least this many other keyframes at same or finer scale

  template <class V>
  void Fields(V& v) {
    v("min_found_ratio", min_found_ratio, "");
    v("min_observations", min_observations, "keyframes");
    v("observation_grace_keyframes", observation_grace_keyframes, "keyframes");
    v("recent_window_keyframes", recent_window_keyframes, "keyframes");
    v("redundant_ratio", redundant_ratio, "");
    v("redundant_observers", redundant_observers, "keyframes");
  }
  void Check() const {
    EVP_CONFIG_CHECK(min_found_ratio >= 0 && min_found_ratio <= 1, "culling.min_found_ratio in [0, 1]");
    EVP_CONFIG_CHECK(min_observations >= 1, "culling.min_observations >= 1");
    EVP_CONFIG_CHECK(observation_grace_keyframes >= 1, "culling.observation_grace_keyframes >= 1");
    EVP_CONFIG_CHECK(recent_window_keyframes >= observation_grace_keyframes,
                     "culling.recent_window_keyframes >= observation_grace_keyframes");
    EVP_CONFIG_CHECK(redundant_ratio > 0 && redundant_ratio <= 1, "culling.redundant_ratio in (0, 1]");
    EVP_CONFIG_CHECK(redundant_observers >= 1, "culling.redundant_observers >= 1");
  }
};

/// Checks the recently created points against the keyframe `current`: erases the weak ones
/// from the map, drops the settled and vanished ones from `recent`. Returns how many it erased.
int CullRecentPoints(Map* map, std::vector<MapPointId>* recent, KeyFrameId current,
                     const CullingOptions& o);

/// Covisible keyframes of `current` (never the root, never `current`) whose points are
/// redundant: more than redundant_ratio of them seen by >= redundant_observers other
/// keyframes at the same or a finer pyramid level (level <= own level + 1).
std::vector<KeyFrameId> FindRedundantKeyFrames(const Map& map, KeyFrameId current,
                                               const CullingOptions& o);

/// Erases what FindRedundantKeyFrames finds (re-checking each after the previous erasures).
/// Returns how many it erased.
int CullRedundantKeyFrames(Map* map, KeyFrameId current, const CullingOptions& o);

}  // namespace evp::slam
