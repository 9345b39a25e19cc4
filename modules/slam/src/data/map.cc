#include "evp/slam/data/map.h"

#include "evp/slam/match/hamming.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace evp::slam {
namespace {
[[noreturn]] void Die(const char* what) {
  std::fprintf(stderr, "evp::slam::Map invariant broken: %s\n", what);
  std::abort();
}
}  // namespace

KeyFrameId Map::AddKeyFrame(std::unique_ptr<KeyFrame> keyframe) {
  const KeyFrameId id(next_kf_++);
  keyframe->id = id;
  if (keyframe->points.size() != static_cast<std::size_t>(keyframe->features->size())) {
    keyframe->points.assign(keyframe->features->size(), MapPointId());
  }
  if (!root_.valid()) root_ = id;
  keyframes_[id] = std::move(keyframe);
  return id;
}

MapPointId Map::AddMapPoint(const Eigen::Vector3d& position_in_world, KeyFrameId reference) {
  const MapPointId id(next_mp_++);
  auto mp = std::make_unique<MapPoint>();
  mp->id = id;
  mp->position_in_world = position_in_world;
  mp->first_keyframe = reference;
  mp->reference_keyframe = reference;
  points_[id] = std::move(mp);
  return id;
}

void Map::AddObservation(KeyFrameId kf_id, int index, MapPointId mp_id) {
  KeyFrame* kf = mutable_keyframe(kf_id);
  MapPoint* mp = mutable_point(mp_id);
  if (!kf || !mp) Die("AddObservation of an unknown keyframe or point");
  if (index < 0 || index >= static_cast<int>(kf->points.size())) Die("keypoint index");
  if (kf->points[index].valid() && kf->points[index] != mp_id) {
    // The keypoint observed another point: drop that observation first.
    EraseObservation(kf_id, kf->points[index]);
  }
  auto it = mp->observations.find(kf_id);
  if (it != mp->observations.end() && it->second != index) {
    kf->points[it->second] = MapPointId();
  }
  mp->observations[kf_id] = index;
  kf->points[index] = mp_id;
}

void Map::EraseObservation(KeyFrameId kf_id, MapPointId mp_id, bool keep_point) {
  MapPoint* mp = mutable_point(mp_id);
  if (!mp) return;
  auto it = mp->observations.find(kf_id);
  if (it == mp->observations.end()) return;
  if (KeyFrame* kf = mutable_keyframe(kf_id)) kf->points[it->second] = MapPointId();
  mp->observations.erase(it);
  if (mp->reference_keyframe == kf_id && !mp->observations.empty()) {
    mp->reference_keyframe = mp->observations.begin()->first;
  }
  if (!keep_point && mp->observations.size() < 2) EraseMapPoint(mp_id);
}

void Map::EraseMapPoint(MapPointId mp_id) {
  auto it = points_.find(mp_id);
  if (it == points_.end()) return;
  for (const auto& [kf_id, index] : it->second->observations) {
    if (KeyFrame* kf = mutable_keyframe(kf_id)) {
      if (kf->points[index] == mp_id) kf->points[index] = MapPointId();
    }
  }
  points_.erase(it);
}

bool Map::EraseKeyFrame(KeyFrameId kf_id) {
  auto it = keyframes_.find(kf_id);
  if (it == keyframes_.end() || kf_id == root_) return false;
  KeyFrame* kf = it->second.get();
  // Observations.
  for (std::size_t i = 0; i < kf->points.size(); ++i) {
    if (kf->points[i].valid()) EraseObservation(kf_id, kf->points[i]);
  }
  // Covisibility edges.
  const std::vector<KeyFrameId> neighbours = kf->ordered_covisibles;
  for (KeyFrameId n : neighbours) {
    if (KeyFrame* other = mutable_keyframe(n)) {
      other->covisibility.erase(kf_id);
      SortCovisibles(other);
    }
  }
  // Spanning tree: each child takes as parent its best-connected candidate among the parent
  // and the siblings already re-parented (ORB-SLAM's SetBadFlag).
  KeyFrameId parent = kf->parent;
  if (!HasKeyFrame(parent)) parent = root_;
  std::set<KeyFrameId> candidates = {parent};
  std::set<KeyFrameId> children = kf->children;
  while (!children.empty()) {
    KeyFrameId best_child, best_parent;
    int best_w = -1;
    for (KeyFrameId c : children) {
      const KeyFrame* child = keyframe(c);
      if (!child) continue;
      for (KeyFrameId cand : candidates) {
        auto w = child->covisibility.find(cand);
        const int weight = w == child->covisibility.end() ? 0 : w->second;
        if (weight > best_w) {
          best_w = weight;
          best_child = c;
          best_parent = cand;
        }
      }
    }
    if (!best_child.valid()) break;
    mutable_keyframe(best_child)->parent = best_parent;
    mutable_keyframe(best_parent)->children.insert(best_child);
    candidates.insert(best_child);
    children.erase(best_child);
  }
  if (KeyFrame* p = mutable_keyframe(kf->parent)) p->children.erase(kf_id);
  const KeyFrame* p = keyframe(parent);
  retired_[kf_id] = Retired{parent, kf->cam_from_world * p->cam_from_world.inverse()};
  keyframes_.erase(it);
  return true;
}

MapPointId Map::ReplaceMapPoint(MapPointId from, MapPointId to) {
  if (from == to) return to;
  MapPoint* a = mutable_point(from);
  MapPoint* b = mutable_point(to);
  if (!a || !b) return to;
  const auto observations = a->observations;
  b->visible += a->visible;
  b->found += a->found;
  // Remove `from` without triggering automatic erasure of `to`.
  for (const auto& [kf_id, index] : observations) {
    KeyFrame* kf = mutable_keyframe(kf_id);
    if (!kf) continue;
    kf->points[index] = MapPointId();
    if (b->observations.count(kf_id) == 0) {
      b->observations[kf_id] = index;
      kf->points[index] = to;
    }
  }
  a->observations.clear();
  points_.erase(from);
  replaced_[from] = to;
  UpdateDescriptor(to);
  return to;
}

MapPointId Map::Resolve(MapPointId id) const {
  for (int guard = 0; guard < 64 && id.valid(); ++guard) {
    if (points_.count(id)) return id;
    auto it = replaced_.find(id);
    if (it == replaced_.end()) return MapPointId();
    id = it->second;
  }
  return MapPointId();
}

void Map::SortCovisibles(KeyFrame* kf) {
  std::vector<std::pair<int, KeyFrameId>> v;
  for (const auto& [id, w] : kf->covisibility) v.emplace_back(w, id);
  std::sort(v.begin(), v.end(), [](const auto& x, const auto& y) {
    return x.first != y.first ? x.first > y.first : x.second < y.second;
  });
  kf->ordered_covisibles.clear();
  for (const auto& e : v) kf->ordered_covisibles.push_back(e.second);
}

void Map::UpdateConnections(KeyFrameId kf_id) {
  KeyFrame* kf = mutable_keyframe(kf_id);
  if (!kf) return;
  std::map<KeyFrameId, int> counts;
  for (MapPointId mp_id : kf->points) {
    const MapPoint* mp = point(mp_id);
    if (!mp) continue;
    for (const auto& obs : mp->observations) {
      if (obs.first != kf_id) ++counts[obs.first];
    }
  }
  // Old edges disappear from the neighbours.
  for (const auto& [other_id, w] : kf->covisibility) {
    if (counts.count(other_id) && counts[other_id] >= min_shared_) continue;
    if (KeyFrame* other = mutable_keyframe(other_id)) {
      other->covisibility.erase(kf_id);
      SortCovisibles(other);
    }
  }
  kf->covisibility.clear();
  KeyFrameId best;
  int best_w = 0;
  for (const auto& [other_id, w] : counts) {
    if (w > best_w) {
      best_w = w;
      best = other_id;
    }
    if (w < min_shared_) continue;
    kf->covisibility[other_id] = w;
    KeyFrame* other = mutable_keyframe(other_id);
    other->covisibility[kf_id] = w;
    SortCovisibles(other);
  }
  // ORB-SLAM: with no edge above the threshold keep the best one.
  if (kf->covisibility.empty() && best.valid()) {
    kf->covisibility[best] = best_w;
    KeyFrame* other = mutable_keyframe(best);
    other->covisibility[kf_id] = best_w;
    SortCovisibles(other);
  }
  SortCovisibles(kf);
  if (!kf->parent.valid() && kf_id != root_ && !kf->ordered_covisibles.empty()) {
    kf->parent = kf->ordered_covisibles.front();
    mutable_keyframe(kf->parent)->children.insert(kf_id);
  }
}

void Map::UpdateDescriptor(MapPointId mp_id) {
  MapPoint* mp = mutable_point(mp_id);
  if (!mp || mp->observations.empty()) return;
  std::vector<const uint8_t*> d;
  for (const auto& [kf_id, index] : mp->observations) {
    if (const KeyFrame* kf = keyframe(kf_id)) d.push_back(kf->features->descriptor(index));
  }
  if (d.empty()) return;
  const int n = static_cast<int>(d.size());
  std::vector<int> dist(n * n, 0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) dist[i * n + j] = dist[j * n + i] = HammingDistance(d[i], d[j]);
  }
  int best = 0, best_median = 1 << 30;
  for (int i = 0; i < n; ++i) {
    std::vector<int> row(dist.begin() + i * n, dist.begin() + (i + 1) * n);
    std::nth_element(row.begin(), row.begin() + (n - 1) / 2, row.end());
    if (row[(n - 1) / 2] < best_median) {
      best_median = row[(n - 1) / 2];
      best = i;
    }
  }
  mp->descriptor = cv::Mat(1, 32, CV_8U);
  std::copy(d[best], d[best] + 32, mp->descriptor.ptr<uint8_t>(0));
}

void Map::UpdateNormalAndDepth(MapPointId mp_id) {
  MapPoint* mp = mutable_point(mp_id);
  if (!mp || mp->observations.empty()) return;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& [kf_id, index] : mp->observations) {
    const KeyFrame* kf = keyframe(kf_id);
    if (!kf) continue;
    const Eigen::Vector3d v = mp->position_in_world - kf->CenterInWorld();
    if (v.norm() > 0) normal += v.normalized();
    ++n;
  }
  const KeyFrame* ref = keyframe(mp->reference_keyframe);
  if (!ref || n == 0) return;
  const double dist = (mp->position_in_world - ref->CenterInWorld()).norm();
  auto obs = mp->observations.find(ref->id);
  if (obs == mp->observations.end()) return;
  const int level = ref->features->keypoint(obs->second).octave;
  const auto& scales = ref->features->scales();
  const double level_factor = scales.scale[level];
  const int levels = scales.num_levels;
  mp->max_distance = dist * level_factor;
  mp->min_distance = mp->max_distance / scales.scale[levels - 1];
  mp->normal = normal.norm() > 0 ? Eigen::Vector3d(normal.normalized()) : normal;
}

std::vector<KeyFrameId> Map::BestCovisibles(KeyFrameId kf_id, int n) const {
  const KeyFrame* kf = keyframe(kf_id);
  if (!kf) return {};
  const auto& v = kf->ordered_covisibles;
  return std::vector<KeyFrameId>(v.begin(), v.begin() + std::min<std::size_t>(n, v.size()));
}

int Map::TrackedPoints(KeyFrameId kf_id, int min_observations) const {
  const KeyFrame* kf = keyframe(kf_id);
  if (!kf) return 0;
  int count = 0;
  for (MapPointId id : kf->points) {
    const MapPoint* mp = point(id);
    if (mp && mp->NumObservations() >= min_observations) ++count;
  }
  return count;
}

bool Map::ResolveCamFromWorld(KeyFrameId kf_id, Eigen::Isometry3d* cam_from_world) const {
  Eigen::Isometry3d chain = Eigen::Isometry3d::Identity();
  KeyFrameId id = kf_id;
  for (int guard = 0; guard < 100000; ++guard) {
    if (const KeyFrame* kf = keyframe(id)) {
      *cam_from_world = chain * kf->cam_from_world;
      return true;
    }
    auto it = retired_.find(id);
    if (it == retired_.end()) return false;
    chain = chain * it->second.cam_from_parent;
    id = it->second.parent;
  }
  return false;
}

void Map::Transform(double s, const Eigen::Isometry3d& new_from_old) {
  const Eigen::Matrix3d R = new_from_old.rotation();
  const Eigen::Vector3d t = new_from_old.translation();
  for (auto& [id, mp] : points_) mp->position_in_world = s * (R * mp->position_in_world) + t;
  for (auto& [id, kf] : keyframes_) {
    // cam_from_new = cam_from_old * old_from_new, with translation scaled.
    const Eigen::Matrix3d Rc = kf->cam_from_world.rotation();
    const Eigen::Vector3d tc = kf->cam_from_world.translation();
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear() = Rc * R.transpose();
    out.translation() = s * tc - out.linear() * t;
    kf->cam_from_world = out;
  }
  for (auto& [id, r] : retired_) r.cam_from_parent.translation() *= s;
  for (auto& [id, mp] : points_) {
    mp->min_distance *= s;
    mp->max_distance *= s;
    mp->normal = R * mp->normal;
  }
}

KeyFrameId Map::AnchorKeyFrame(const MapPoint& point) const {
  if (keyframes_.count(point.reference_keyframe)) return point.reference_keyframe;
  return point.observations.empty() ? KeyFrameId() : point.observations.begin()->first;
}

void Map::ScaleAfter(KeyFrameId anchor, const std::function<double(KeyFrameId)>& scale_of) {
  // Old and new centre of every keyframe that moves, walking the chain from the newest
  // keyframe at or before the anchor; with none, the first keyframe is scaled about itself.
  struct Move {
    Eigen::Vector3d old_center, new_center;
    double scale;
  };
  std::unordered_map<KeyFrameId, Move> moves;
  const std::vector<KeyFrameId> ids = KeyFrameIds();
  const KeyFrame* previous = nullptr;
  Eigen::Vector3d previous_new = Eigen::Vector3d::Zero();
  for (KeyFrameId id : ids) {
    KeyFrame* kf = keyframes_.at(id).get();
    const Eigen::Vector3d c = kf->CenterInWorld();
    if (id <= anchor) {
      previous = kf;
      previous_new = c;
      continue;
    }
    const double s = scale_of(id);
    const Eigen::Vector3d c_new =
        previous ? Eigen::Vector3d(previous_new + s * (c - previous->CenterInWorld())) : c;
    moves[id] = {c, c_new, s};
    previous = kf;
    previous_new = c_new;
  }
  for (auto& [id, mp] : points_) {
    auto it = moves.find(AnchorKeyFrame(*mp));
    if (it == moves.end()) continue;
    const Move& m = it->second;
    mp->position_in_world = m.new_center + m.scale * (mp->position_in_world - m.old_center);
    mp->min_distance *= m.scale;
    mp->max_distance *= m.scale;
  }
  for (const auto& [id, m] : moves) {
    Eigen::Isometry3d& cw = keyframes_.at(id)->cam_from_world;
    cw.translation() = -(cw.linear() * m.new_center);
  }
  for (auto& [id, r] : retired_) {
    if (id > anchor) r.cam_from_parent.translation() *= scale_of(id);
  }
}

const KeyFrame* Map::keyframe(KeyFrameId id) const {
  auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second.get();
}
KeyFrame* Map::mutable_keyframe(KeyFrameId id) {
  auto it = keyframes_.find(id);
  return it == keyframes_.end() ? nullptr : it->second.get();
}
const MapPoint* Map::point(MapPointId id) const {
  auto it = points_.find(id);
  return it == points_.end() ? nullptr : it->second.get();
}
MapPoint* Map::mutable_point(MapPointId id) {
  auto it = points_.find(id);
  return it == points_.end() ? nullptr : it->second.get();
}

std::vector<KeyFrameId> Map::KeyFrameIds() const {
  std::vector<KeyFrameId> ids;
  for (const auto& kv : keyframes_) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  return ids;
}
std::vector<MapPointId> Map::PointIds() const {
  std::vector<MapPointId> ids;
  for (const auto& kv : points_) ids.push_back(kv.first);
  std::sort(ids.begin(), ids.end());
  return ids;
}

void Map::Clear() {
  keyframes_.clear();
  points_.clear();
  retired_.clear();
  replaced_.clear();
  root_ = KeyFrameId();
  next_kf_ = 0;
  next_mp_ = 0;
}

}  // namespace evp::slam
