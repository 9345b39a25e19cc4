#include "evp/slam/module/local_mapper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <mutex>
#include <unordered_map>
#include <unordered_set>

#include "evp/common/time.h"
#include "evp/slam/match/fuse_search.h"
#include "evp/slam/match/projection_matcher.h"
#include "evp/slam/match/triangulation_matcher.h"

namespace evp::slam {
namespace {

double MedianDepth(const Map& map, const KeyFrame& kf) {
  std::vector<double> z;
  for (MapPointId id : kf.points) {
    if (const MapPoint* mp = map.point(id)) z.push_back((kf.cam_from_world * mp->position_in_world).z());
  }
  if (z.empty()) return -1;
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  return z[z.size() / 2];
}

}  // namespace

BundleProblem MakeBundleProblem(const Map& map, const std::vector<KeyFrameId>& free,
                                const std::vector<KeyFrameId>& fixed,
                                std::vector<std::pair<KeyFrameId, MapPointId>>* observation_ids) {
  BundleProblem p;
  std::unordered_map<KeyFrameId, int> kf_index;
  std::unordered_map<MapPointId, int> pt_index;
  auto add_kf = [&](KeyFrameId id, bool is_fixed) {
    const KeyFrame* kf = map.keyframe(id);
    if (!kf || kf_index.count(id)) return;
    kf_index[id] = static_cast<int>(p.keyframes.size());
    p.keyframes.push_back({id.value, kf->cam_from_world, is_fixed || id == map.root(), kf->gravity});
    p.intrinsics = kf->features->intrinsics();
  };
  for (KeyFrameId id : free) add_kf(id, false);
  for (KeyFrameId id : fixed) add_kf(id, true);
  for (KeyFrameId id : free) {
    const KeyFrame* kf = map.keyframe(id);
    if (!kf) continue;
    for (MapPointId mp_id : kf->points) {
      const MapPoint* mp = map.point(mp_id);
      if (!mp || pt_index.count(mp_id)) continue;
      pt_index[mp_id] = static_cast<int>(p.points.size());
      p.points.push_back({mp_id.value, mp->position_in_world, false});
    }
  }
  for (const auto& [mp_id, pi] : pt_index) {
    const MapPoint* mp = map.point(mp_id);
    for (const auto& [kf_id, index] : mp->observations) {
      auto it = kf_index.find(kf_id);
      if (it == kf_index.end()) continue;
      const KeyFrame* kf = map.keyframe(kf_id);
      const auto& kp = kf->features->keypoint(index);
      p.observations.push_back({it->second, pi, Eigen::Vector2d(kp.pt.x, kp.pt.y),
                                kf->features->scales().inv_sigma2[kp.octave]});
      if (observation_ids) observation_ids->emplace_back(kf_id, mp_id);
    }
  }
  return p;
}

MappingStats LocalMapper::Process(KeyFrameId kf, const std::atomic<bool>* abort_ba,
                                  const std::atomic<int64_t>* map_epoch) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  const double cpu0 = ThreadCpuMs();
  auto lap = [t = t0]() mutable {
    const auto now = Clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - t).count();
    t = now;
    return ms;
  };
  MappingStats stats;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    if (!map_->HasKeyFrame(kf)) return stats;
    // Points the new keyframe observes that it did not create are settled; new ones come below.
    stats.culled_points = CullRecentPoints(map_, &recent_, kf, options_.culling);
  }
  stats.cull_points_ms = lap();
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    stats.new_points = CreateNewPoints(kf);
  }
  stats.triangulation_ms = lap();
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    stats.fused_points = Fuse(kf);
  }
  stats.fuse_ms = lap();
  if (options_.local_ba && !(abort_ba && abort_ba->load())) {
    stats.ba_run = LocalBundleAdjust(kf, abort_ba, map_epoch, &stats.ba_outliers, &stats.ba_aborted);
  }
  stats.ba_ms = lap();
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    stats.culled_keyframes = CullRedundantKeyFrames(map_, kf, options_.culling);
  }
  stats.cull_keyframes_ms = lap();
  stats.duration_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  stats.cpu_ms = ThreadCpuMs() - cpu0;
  return stats;
}

int LocalMapper::CreateNewPoints(KeyFrameId kf_id) {
  const KeyFrame* kf1 = map_->keyframe(kf_id);
  if (!kf1) return 0;
  const auto& f1 = *kf1->features;
  const auto& scales = f1.scales();
  const Eigen::Vector3d c1 = kf1->CenterInWorld();
  const Eigen::Matrix3d K = f1.intrinsics().K();
  const double ratio_factor = options_.scale_consistency * scales.scale_factor;
  int created = 0;
  for (KeyFrameId n_id : map_->BestCovisibles(kf_id, options_.triangulation_neighbours)) {
    const KeyFrame* kf2 = map_->keyframe(n_id);
    if (!kf2) continue;
    const double baseline = (kf2->CenterInWorld() - c1).norm();
    const double depth = MedianDepth(*map_, *kf2);
    if (depth <= 0 || baseline / depth < options_.min_baseline_ratio) continue;
    const Eigen::Matrix3d f12 = FundamentalFromPoses(
        kf1->cam_from_world.linear(), kf1->cam_from_world.translation(),
        kf2->cam_from_world.linear(), kf2->cam_from_world.translation(), K, K);
    std::vector<bool> avail1(kf1->points.size()), avail2(kf2->points.size());
    for (std::size_t i = 0; i < avail1.size(); ++i) avail1[i] = !map_->HasPoint(kf1->points[i]);
    for (std::size_t i = 0; i < avail2.size(); ++i) avail2[i] = !map_->HasPoint(kf2->points[i]);
    std::vector<std::pair<int, int>> matches;
    SearchForTriangulation(matcher_, scales, f1.view(), avail1, kf2->features->view(), avail2,
                           f12, &matches);
    const auto& f2 = *kf2->features;
    for (const auto& [i1, i2] : matches) {
      if (kf1->points[i1].valid() || kf2->points[i2].valid()) continue;
      const auto& k1 = f1.keypoint(i1);
      const auto& k2 = f2.keypoint(i2);
      TriangulationView v1{f1.intrinsics(), kf1->cam_from_world, {k1.pt.x, k1.pt.y},
                           scales.scale[k1.octave]};
      TriangulationView v2{f2.intrinsics(), kf2->cam_from_world, {k2.pt.x, k2.pt.y},
                           f2.scales().scale[k2.octave]};
      const auto tp = TriangulateChecked(options_.triangulation, v1, v2);
      if (!tp) continue;
      const double d1 = (tp->point_in_world - c1).norm();
      const double d2 = (tp->point_in_world - kf2->CenterInWorld()).norm();
      if (d1 <= 0 || d2 <= 0) continue;
      const double ratio_dist = d2 / d1;
      const double ratio_octave = scales.scale[k1.octave] / f2.scales().scale[k2.octave];
      if (ratio_dist * ratio_factor < ratio_octave || ratio_dist > ratio_octave * ratio_factor) {
        continue;
      }
      const MapPointId mp = map_->AddMapPoint(tp->point_in_world, kf_id);
      map_->AddObservation(kf_id, i1, mp);
      map_->AddObservation(n_id, i2, mp);
      map_->UpdatePoint(mp);
      recent_.push_back(mp);
      ++created;
    }
  }
  return created;
}

int LocalMapper::FuseInto(KeyFrameId target_id, const std::vector<MapPointId>& points) {
  int fused = 0;
  for (const FuseMatch& m :
       SearchFuseMatches(*map_, target_id, points, matcher_, options_.fuse_min_view_cos)) {
    const MapPointId mp = map_->Resolve(m.point);
    const KeyFrame* target = map_->keyframe(target_id);
    if (!mp.valid() || !target || map_->point(mp)->observations.count(target_id)) continue;
    const MapPointId existing = target->points[m.keypoint];
    if (map_->HasPoint(existing)) {
      if (existing == mp) continue;
      // Keep the point with more observations.
      if (map_->point(existing)->NumObservations() > map_->point(mp)->NumObservations()) {
        map_->ReplaceMapPoint(mp, existing);
      } else {
        map_->ReplaceMapPoint(existing, mp);
      }
    } else {
      map_->AddObservation(target_id, m.keypoint, mp);
    }
    ++fused;
  }
  return fused;
}

int LocalMapper::Fuse(KeyFrameId kf_id) {
  std::vector<KeyFrameId> targets;
  std::unordered_set<KeyFrameId> seen = {kf_id};
  for (KeyFrameId n : map_->BestCovisibles(kf_id, options_.fuse_neighbours)) {
    if (seen.insert(n).second) targets.push_back(n);
  }
  const std::size_t first = targets.size();
  for (std::size_t i = 0; i < first; ++i) {
    for (KeyFrameId n2 : map_->BestCovisibles(targets[i], options_.fuse_second_neighbours)) {
      if (seen.insert(n2).second) targets.push_back(n2);
    }
  }
  int fused = 0;
  // The current keyframe's points into the neighbours.
  for (KeyFrameId t : targets) {
    const KeyFrame* kf = map_->keyframe(kf_id);
    std::vector<MapPointId> pts;
    for (MapPointId id : kf->points) {
      if (map_->HasPoint(id)) pts.push_back(id);
    }
    fused += FuseInto(t, pts);
  }
  // The neighbours' points into the current keyframe.
  std::vector<MapPointId> candidates;
  std::unordered_set<MapPointId> cand_seen;
  for (KeyFrameId t : targets) {
    const KeyFrame* kf = map_->keyframe(t);
    if (!kf) continue;
    for (MapPointId id : kf->points) {
      if (map_->HasPoint(id) && cand_seen.insert(id).second) candidates.push_back(id);
    }
  }
  fused += FuseInto(kf_id, candidates);
  // Refresh the current keyframe's points and connections.
  const KeyFrame* kf = map_->keyframe(kf_id);
  for (MapPointId id : kf->points) {
    if (map_->HasPoint(id)) map_->UpdatePoint(id);
  }
  map_->UpdateConnections(kf_id);
  return fused;
}

bool LocalMapper::LocalBundleAdjust(KeyFrameId kf_id, const std::atomic<bool>* abort,
                                    const std::atomic<int64_t>* epoch, int* outliers,
                                    bool* aborted) {
  BundleProblem problem;
  std::vector<std::pair<KeyFrameId, MapPointId>> obs_ids;
  int64_t epoch_before = epoch ? epoch->load() : 0;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    const KeyFrame* kf = map_->keyframe(kf_id);
    if (!kf) return false;
    std::vector<KeyFrameId> free = {kf_id};
    if (static_cast<int>(map_->NumKeyFrames()) <= options_.ba_all_free_max_keyframes) {
      for (KeyFrameId n : map_->KeyFrameIds()) {
        if (n != kf_id) free.push_back(n);
      }
    } else {
      for (KeyFrameId n : kf->ordered_covisibles) free.push_back(n);
    }
    std::unordered_set<KeyFrameId> in_free(free.begin(), free.end());
    std::unordered_set<KeyFrameId> fixed_set;
    std::vector<KeyFrameId> fixed;
    for (KeyFrameId id : free) {
      const KeyFrame* k = map_->keyframe(id);
      for (MapPointId mp_id : k->points) {
        const MapPoint* mp = map_->point(mp_id);
        if (!mp) continue;
        for (const auto& obs : mp->observations) {
          if (!in_free.count(obs.first) && (int)fixed.size() < options_.ba_max_fixed_keyframes &&
              fixed_set.insert(obs.first).second) {
            fixed.push_back(obs.first);
          }
        }
      }
    }
    if (free.size() + fixed.size() < 2) return false;
    problem = MakeBundleProblem(*map_, free, fixed, &obs_ids);
  }
  const auto result = LocalBundleAdjustment(options_.ba, problem, abort);
  *aborted = result.aborted;
  if (!result.success) return false;
  std::lock_guard<std::mutex> lock(map_->mutex());
  if (epoch && epoch->load() != epoch_before) return false;  // the map moved meanwhile
  for (int o : result.outlier_observations) {
    map_->EraseObservation(obs_ids[o].first, obs_ids[o].second);
  }
  *outliers = static_cast<int>(result.outlier_observations.size());
  for (const auto& k : result.keyframes) {
    if (k.fixed) continue;
    if (KeyFrame* kf = map_->mutable_keyframe(KeyFrameId(k.id))) kf->cam_from_world = k.cam_from_world;
  }
  for (const auto& p : result.points) {
    const MapPointId id(p.id);
    if (MapPoint* mp = map_->mutable_point(id)) {
      mp->position_in_world = p.point_in_world;
      map_->UpdateNormalAndDepth(id);
    }
  }
  return true;
}

bool LocalMapper::GlobalBundleAdjust(int iterations) {
  BundleProblem problem;
  std::vector<std::pair<KeyFrameId, MapPointId>> obs_ids;
  {
    std::lock_guard<std::mutex> lock(map_->mutex());
    problem = MakeBundleProblem(*map_, map_->KeyFrameIds(), {}, &obs_ids);
  }
  BundleAdjustmentOptions o = options_.ba;
  o.max_iterations_first = iterations;
  o.drop_outliers = false;
  const auto result = GlobalBundleAdjustment(o, problem, nullptr);
  if (!result.success) return false;
  std::lock_guard<std::mutex> lock(map_->mutex());
  for (const auto& k : result.keyframes) {
    if (KeyFrame* kf = map_->mutable_keyframe(KeyFrameId(k.id))) kf->cam_from_world = k.cam_from_world;
  }
  for (const auto& p : result.points) {
    if (MapPoint* mp = map_->mutable_point(MapPointId(p.id))) mp->position_in_world = p.point_in_world;
  }
  for (int o2 : result.outlier_observations) {
    map_->EraseObservation(obs_ids[o2].first, obs_ids[o2].second);
  }
  for (MapPointId id : map_->PointIds()) map_->UpdatePoint(id);
  return true;
}

}  // namespace evp::slam
