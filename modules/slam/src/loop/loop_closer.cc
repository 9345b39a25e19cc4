#include "evp/slam/loop/loop_closer.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <random>
#include <map>
#include <unordered_map>
#include <unordered_set>

#include "evp/slam/loop/sim3_poses.h"
#include "evp/slam/match/bow_matcher.h"
#include "evp/slam/match/fuse_search.h"
#include "evp/slam/match/projection_matcher.h"
#include "evp/slam/module/tracker.h"
#include "evp/slam/solve/sim3.h"

namespace evp::slam {

void LoopCloser::Reset() {
  groups_.clear();
  last_loop_ = KeyFrameId();
  loop_edges_.clear();
}

LoopResult LoopCloser::Process(KeyFrameId kf, std::vector<LoopResult::Correction>* corrections,
                               bool metric_map) {
  const bool estimate_scale =
      options_.scale == "estimated" || (options_.scale == "auto" && !metric_map);
  const auto t0 = std::chrono::steady_clock::now();
  LoopResult result;
  result.current = kf;
  std::lock_guard<std::mutex> lock(map_->mutex());
  for (KeyFrameId candidate : Detect(kf, &result)) {
    Sim3 loop_from_current;
    std::vector<MapPointId> matches, loop_points;
    int inliers = 0;
    if (!ComputeTransform(kf, candidate, estimate_scale, &loop_from_current, &matches,
                          &loop_points, &inliers, &result.rejected)) {
      continue;
    }
    result.rejected.clear();
    result.loop = candidate;
    result.inliers = inliers;
    result.scale = loop_from_current.scale;
    Correct(kf, candidate, loop_from_current, estimate_scale, matches, loop_points, &result);
    if (corrections) {
      corrections->insert(corrections->end(), result.corrections.begin(), result.corrections.end());
    }
    break;
  }
  if (result.detected && !result.accepted && result.rejected.empty()) {
    result.rejected = "transform";
  }
  result.duration_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

std::vector<KeyFrameId> LoopCloser::Detect(KeyFrameId kf, LoopResult* result) {
  const KeyFrame* k = map_->keyframe(kf);
  const KeyFrameDatabase::Entry* entry = database_->Get(kf);
  if (!k || !entry || map_->NumKeyFrames() < options_.min_keyframes) return {};
  if (last_loop_.valid() && kf.value - last_loop_.value < options_.min_keyframes_since_loop) {
    return {};
  }
  // The lowest score against the covisible keyframes: a loop candidate must do better.
  double min_score = 1.0;
  for (const auto& [other, weight] : k->covisibility) {
    if (const auto* e = database_->Get(other)) min_score = std::min(min_score, ScoreL1(entry->bow, e->bow));
  }
  if (k->covisibility.empty()) {
    groups_.clear();
    return {};
  }
  std::vector<KeyFrameId> candidates;
  for (KeyFrameId c : database_->LoopCandidates(kf, min_score, *map_, place_.query)) {
    if (kf.value - c.value >= options_.min_keyframe_gap) candidates.push_back(c);
  }
  if (candidates.empty()) {
    groups_.clear();
    return {};
  }
  result->candidates = true;
  // Group consistency (ORB-SLAM2 LoopClosing::DetectLoop): a candidate and its covisibles form a
  // group; it is consistent with a group of the previous keyframe when they share a keyframe.
  std::vector<Group> current;
  std::vector<bool> extended(groups_.size(), false);
  std::vector<KeyFrameId> enough;
  for (KeyFrameId c : candidates) {
    Group g;
    g.keyframes.insert(c);
    for (const auto& [other, weight] : map_->keyframe(c)->covisibility) g.keyframes.insert(other);
    bool consistent_with_some = false, added = false;
    for (std::size_t p = 0; p < groups_.size(); ++p) {
      bool shares = false;
      for (KeyFrameId id : g.keyframes) {
        if (groups_[p].keyframes.count(id)) {
          shares = true;
          break;
        }
      }
      if (!shares) continue;
      consistent_with_some = true;
      const int consistency = groups_[p].consistency + 1;
      if (!extended[p]) {
        current.push_back({g.keyframes, consistency});
        extended[p] = true;
      }
      if (consistency >= options_.consistency && !added) {
        enough.push_back(c);
        added = true;
      }
    }
    if (!consistent_with_some) {
      current.push_back({g.keyframes, 0});
      if (options_.consistency == 0) enough.push_back(c);
    }
  }
  groups_ = std::move(current);
  result->detected = !enough.empty();
  return enough;
}

bool LoopCloser::ComputeTransform(KeyFrameId kf_id, KeyFrameId cand_id, bool estimate_scale,
                                  Sim3* loop_from_current, std::vector<MapPointId>* matches,
                                  std::vector<MapPointId>* loop_points, int* inliers,
                                  std::string* why) {
  const KeyFrame* kf = map_->keyframe(kf_id);
  const KeyFrame* cand = map_->keyframe(cand_id);
  const auto* ek = database_->Get(kf_id);
  const auto* ec = database_->Get(cand_id);
  if (!kf || !cand || !ek || !ec) return false;
  const auto& f = *kf->features;
  const auto& cf = *cand->features;
  // Candidate map points -> current keypoints with map points, by BoW (ORB-SLAM2 SearchByBoW
  // between the two keyframes): 3D-3D pairs, current map frame -> loop map frame.
  std::vector<bool> mask(cand->points.size());
  for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = map_->HasPoint(cand->points[i]);
  std::vector<int> bow;
  SearchByBoW(matcher_, place_.bow_ratio, place_.bow_check_orientation, cf.view(), ec->features,
              mask, f.view(), ek->features, &bow);
  struct Pair {
    int kf_index, cand_index;  // cand_index < 0: found by the guided search
    MapPointId cur, loop;
  };
  std::vector<Pair> pairs;
  for (std::size_t q = 0; q < bow.size(); ++q) {
    if (bow[q] < 0 || !map_->HasPoint(kf->points[bow[q]])) continue;
    if (kf->points[bow[q]] == cand->points[q]) continue;  // already the same point
    pairs.push_back({bow[q], static_cast<int>(q), kf->points[bow[q]], cand->points[q]});
  }
  if (static_cast<int>(pairs.size()) < options_.min_bow_matches) {
    *why = "bow_matches";
    return false;
  }
  const double chi2 = options_.reprojection_chi2;
  // Reprojection test of a pair under loop_from_current: the loop point in the current
  // keyframe, and (for BoW pairs) the current point in the candidate.
  auto reprojects = [&](const Pair& p, const Sim3& loop_from_cur) {
    const Sim3 cur_from_loop = loop_from_cur.Inverse();
    const Eigen::Vector3d in_kf = kf->cam_from_world * (cur_from_loop * map_->point(p.loop)->position_in_world);
    if (in_kf.z() <= 0) return false;
    const auto& kp = f.keypoint(p.kf_index);
    const Eigen::Vector2d e = f.intrinsics().Project(in_kf) - Eigen::Vector2d(kp.pt.x, kp.pt.y);
    if (e.squaredNorm() * f.scales().inv_sigma2[kp.octave] > chi2) return false;
    if (p.cand_index < 0) return true;
    const Eigen::Vector3d in_cand = cand->cam_from_world * (loop_from_cur * map_->point(p.cur)->position_in_world);
    if (in_cand.z() <= 0) return false;
    const auto& ckp = cf.keypoint(p.cand_index);
    const Eigen::Vector2d e2 = cf.intrinsics().Project(in_cand) - Eigen::Vector2d(ckp.pt.x, ckp.pt.y);
    return e2.squaredNorm() * cf.scales().inv_sigma2[ckp.octave] <= chi2;
  };
  auto fit = [&](const std::vector<int>& use) -> std::optional<Sim3> {
    std::vector<Eigen::Vector3d> a, b;
    for (int k : use) {
      a.push_back(map_->point(pairs[k].cur)->position_in_world);
      b.push_back(map_->point(pairs[k].loop)->position_in_world);
    }
    return AlignUmeyama(a, b, estimate_scale);
  };
  // RANSAC over minimal sets of 3 pairs (SE(3), or Sim(3) with estimate_scale).
  std::mt19937 rng(static_cast<uint32_t>(kf_id.value * 7919 + cand_id.value));
  std::vector<int> best_inliers;
  const int n = static_cast<int>(pairs.size());
  for (int it = 0; it < options_.ransac_iterations; ++it) {
    std::vector<int> sample;
    while (sample.size() < 3) {
      const int k = static_cast<int>(rng() % static_cast<uint32_t>(n));
      if (std::find(sample.begin(), sample.end(), k) == sample.end()) sample.push_back(k);
    }
    const auto model = fit(sample);
    if (!model) continue;
    std::vector<int> in;
    for (int k = 0; k < n; ++k) {
      if (reprojects(pairs[k], *model)) in.push_back(k);
    }
    if (in.size() > best_inliers.size()) best_inliers = in;
  }
  if (static_cast<int>(best_inliers.size()) < options_.min_ransac_inliers) {
    *why = "ransac_inliers";
    return false;
  }
  auto model = fit(best_inliers);
  if (!model) {
    *why = "ransac_inliers";
    return false;
  }
  // Guided search: the points of the candidate and its covisibles, projected into the current
  // keyframe with the transform (its pose moved into the loop's frame); new pairs where the
  // current keypoint has a point of its own.
  const Eigen::Isometry3d corrected = MoveRigid(kf->cam_from_world, *model);
  matches->assign(f.size(), MapPointId());
  std::vector<bool> taken(f.size(), false);
  std::unordered_set<MapPointId> seen;
  for (int k : best_inliers) {
    (*matches)[pairs[k].kf_index] = pairs[k].loop;
    taken[pairs[k].kf_index] = true;
    seen.insert(pairs[k].loop);
  }
  loop_points->clear();
  std::vector<KeyFrameId> loop_kfs = {cand_id};
  for (const auto& [other, weight] : cand->covisibility) loop_kfs.push_back(other);
  const Eigen::Vector3d center = corrected.inverse().translation();
  std::vector<ProjectionQuery> queries;
  std::vector<MapPointId> ids;
  cv::Mat desc;
  std::unordered_set<MapPointId> listed;
  for (KeyFrameId id : loop_kfs) {
    const KeyFrame* lk = map_->keyframe(id);
    if (!lk) continue;
    for (MapPointId mp_id : lk->points) {
      if (!mp_id.valid() || !listed.insert(mp_id).second) continue;
      const MapPoint* mp = map_->point(mp_id);
      if (!mp || mp->descriptor.empty()) continue;
      loop_points->push_back(mp_id);
      if (seen.count(mp_id)) continue;
      const Eigen::Vector3d pc = corrected * mp->position_in_world;
      if (pc.z() <= 0) continue;
      const Eigen::Vector2d uv = f.intrinsics().Project(pc);
      if (!f.bounds().Contains(uv.x(), uv.y())) continue;
      const Eigen::Vector3d ray = mp->position_in_world - center;
      const double dist = ray.norm();
      if (dist < 0.8 * mp->min_distance || dist > 1.2 * mp->max_distance) continue;
      const double view_cos = ray.dot(mp->normal) / dist;
      if (view_cos < 0.5) continue;
      const int level = f.scales().PredictLevel(dist, mp->max_distance);
      queries.push_back(MakeLocalMapQuery(matcher_, f.scales(), static_cast<float>(uv.x()),
                                          static_cast<float>(uv.y()), level,
                                          static_cast<float>(view_cos),
                                          options_.guided_radius_multiplier));
      ids.push_back(mp_id);
      desc.push_back(mp->descriptor);
    }
  }
  std::vector<int> use = best_inliers;
  if (!queries.empty()) {
    std::vector<int> found;
    SearchByProjection(matcher_, queries, desc, f.view(), &taken, &found);
    for (std::size_t q = 0; q < found.size(); ++q) {
      if (found[q] < 0) continue;
      const MapPointId cur = kf->points[found[q]];
      if (map_->HasPoint(cur) && cur != ids[q]) {
        pairs.push_back({found[q], -1, cur, ids[q]});
        use.push_back(static_cast<int>(pairs.size()) - 1);
      } else if (!map_->HasPoint(cur)) {
        (*matches)[found[q]] = ids[q];  // fused by observation; not part of the fit
      }
    }
  }
  // Refit on every pair that reprojects, count, and keep those as the loop's matches.
  for (int round = 0; round < 2; ++round) {
    auto refit = fit(use);
    if (!refit) break;
    model = refit;
    std::vector<int> keep;
    for (int k : use) {
      if (reprojects(pairs[k], *model)) keep.push_back(k);
    }
    use.swap(keep);
    if (static_cast<int>(use.size()) < 3) break;
  }
  // The transform by resection over every loop point the current keyframe sees (3D-3D pairs and
  // the guided search's matches), its scale from the depth ratios (loop_resection.h).
  std::vector<MapPointId> loop_of = *matches;
  for (int k : use) loop_of[pairs[k].kf_index] = pairs[k].loop;
  std::vector<LoopObservation> observations;
  std::vector<int> observed_keypoint;
  for (std::size_t i = 0; i < loop_of.size(); ++i) {
    if (!map_->HasPoint(loop_of[i])) continue;
    const auto& kp = f.keypoint(static_cast<int>(i));
    LoopObservation o;
    o.loop = {map_->point(loop_of[i])->position_in_world, {kp.pt.x, kp.pt.y},
              f.scales().inv_sigma2[kp.octave]};
    if (map_->HasPoint(kf->points[i])) {
      o.current_point_in_world = map_->point(kf->points[i])->position_in_world;
    }
    observations.push_back(o);
    observed_keypoint.push_back(static_cast<int>(i));
  }
  const auto resection = ResectLoop(options_.resection, f.intrinsics(), kf->cam_from_world, *model,
                                    observations, estimate_scale);
  if (!resection) {
    *why = "resection";
    return false;
  }
  model = resection->loop_from_current;
  {
    std::vector<int> keep;
    for (int k : use) {
      if (reprojects(pairs[k], *model)) keep.push_back(k);
    }
    use.swap(keep);
  }
  *loop_from_current = *model;
  // The loop's matches: the resection's inliers (fused into the current keyframe).
  for (auto& m : *matches) m = MapPointId();
  for (std::size_t o = 0; o < observations.size(); ++o) {
    if (resection->inlier[o]) (*matches)[observed_keypoint[o]] = loop_of[observed_keypoint[o]];
  }
  *inliers = static_cast<int>(use.size());
  if (*inliers < options_.min_total_inliers) {
    *why = "guided_inliers";
    return false;
  }
  // Plausibility: the correction is the drift accumulated since the loop keyframe, which in a
  // metric map is a small fraction of the path flown in between; a repeating texture (tiles,
  // crop rows) can fit a transform one period off, which this rejects.
  const double correction_m =
      ((*loop_from_current) * kf->CenterInWorld() - kf->CenterInWorld()).norm();
  if (correction_m > options_.max_correction_m +
                         options_.max_correction_path_fraction * PathLength(cand_id, kf_id)) {
    *why = "implausible_correction";
    return false;
  }
  return true;
}

double LoopCloser::PathLength(KeyFrameId from, KeyFrameId to) const {
  double length = 0;
  const KeyFrame* previous = nullptr;
  for (KeyFrameId id : map_->KeyFrameIds()) {
    if (id < from || id > to) continue;
    const KeyFrame* k = map_->keyframe(id);
    if (previous) length += (k->CenterInWorld() - previous->CenterInWorld()).norm();
    previous = k;
  }
  return length;
}

int LoopCloser::FuseInto(KeyFrameId target_id, const std::vector<MapPointId>& points) {
  int fused = 0;
  for (const FuseMatch& m :
       SearchFuseMatches(*map_, target_id, points, matcher_, options_.fuse_min_view_cos)) {
    const MapPointId loop_mp = map_->Resolve(m.point);
    const KeyFrame* target = map_->keyframe(target_id);
    if (!loop_mp.valid() || !target || map_->point(loop_mp)->observations.count(target_id)) continue;
    const MapPointId existing = target->points[m.keypoint];
    if (map_->HasPoint(existing)) {
      if (existing == loop_mp) continue;
      map_->ReplaceMapPoint(existing, loop_mp);  // the loop side's point survives
    } else {
      map_->AddObservation(target_id, m.keypoint, loop_mp);
    }
    ++fused;
  }
  return fused;
}

void LoopCloser::Correct(KeyFrameId kf_id, KeyFrameId loop_id, const Sim3& loop_from_current,
                         bool estimate_scale, const std::vector<MapPointId>& matches,
                         const std::vector<MapPointId>& loop_points, LoopResult* result) {
  // Poses before the loop (the measurements of the essential graph's old edges).
  std::map<KeyFrameId, Eigen::Isometry3d> old_pose;
  for (const auto& [id, k] : map_->keyframes()) old_pose[id] = k->cam_from_world;
  const KeyFrame* kf = map_->keyframe(kf_id);
  std::vector<KeyFrameId> connected = {kf_id};
  for (const auto& [other, weight] : kf->covisibility) connected.push_back(other);
  std::map<KeyFrameId, std::set<KeyFrameId>> previous_links;
  for (KeyFrameId id : connected) {
    for (const auto& [other, weight] : map_->keyframe(id)->covisibility) previous_links[id].insert(other);
  }
  // 1. Move the current keyframe, its covisibles and their points by the loop transform. Each
  // keyframe's similarity cam_from_world (its old local scale) is kept for the essential graph:
  // 1 / scale for the moved ones, 1 for the others.
  const Eigen::Vector3d center_before = map_->keyframe(kf_id)->CenterInWorld();
  std::unordered_map<KeyFrameId, double> local_scale;
  // Which keyframe moved each point: in step 5 the point follows that keyframe, not its anchor
  // (ORB-SLAM2's mnCorrectedReference), since it was moved into that keyframe's frame.
  std::unordered_map<MapPointId, KeyFrameId> moved;
  for (KeyFrameId id : connected) {
    KeyFrame* k = map_->mutable_keyframe(id);
    for (MapPointId mp_id : k->points) {
      MapPoint* mp = map_->mutable_point(mp_id);
      if (!mp || !moved.emplace(mp_id, id).second) continue;
      mp->position_in_world = loop_from_current * mp->position_in_world;
    }
    k->cam_from_world = MoveRigid(old_pose[id], loop_from_current);
    local_scale[id] = 1.0 / loop_from_current.scale;
  }
  for (const auto& [id, by] : moved) {
    if (map_->HasPoint(id)) map_->UpdateNormalAndDepth(id);
  }
  result->correction_m = (map_->keyframe(kf_id)->CenterInWorld() - center_before).norm();
  // 2. Fuse: the current keyframe's matches, then the loop points into the connected keyframes.
  int fused = 0;
  for (int i = 0; i < static_cast<int>(matches.size()); ++i) {
    const MapPointId loop_mp = map_->Resolve(matches[i]);
    if (!map_->HasPoint(loop_mp)) continue;
    const MapPointId existing = map_->keyframe(kf_id)->points[i];
    if (map_->HasPoint(existing)) {
      if (existing == loop_mp) continue;
      map_->ReplaceMapPoint(existing, loop_mp);
    } else if (!map_->point(loop_mp)->observations.count(kf_id)) {
      map_->AddObservation(kf_id, i, loop_mp);
    }
    ++fused;
  }
  for (KeyFrameId id : connected) fused += FuseInto(id, loop_points);
  result->fused = fused;
  // 3. New links across the loop.
  std::vector<std::pair<KeyFrameId, KeyFrameId>> loop_links;
  const std::set<KeyFrameId> connected_set(connected.begin(), connected.end());
  for (KeyFrameId id : connected) {
    if (!map_->HasKeyFrame(id)) continue;
    map_->UpdateConnections(id);
    for (const auto& [other, weight] : map_->keyframe(id)->covisibility) {
      if (previous_links[id].count(other) || connected_set.count(other)) continue;
      if ((id != kf_id || other != loop_id) && weight < options_.strong_covisibility) continue;
      loop_links.emplace_back(id, other);
    }
  }
  // 4. Essential graph: spanning tree, strong covisibility, old loop edges (measured with the
  // poses before the loop) and the new loop links (measured with the corrected poses).
  std::vector<PoseGraphNode> nodes;
  std::vector<Sim3> before;  // each node's similarity as it enters the graph
  std::unordered_map<KeyFrameId, int> index;
  for (KeyFrameId id : map_->KeyFrameIds()) {
    index[id] = static_cast<int>(nodes.size());
    const auto it = local_scale.find(id);
    before.push_back(ToSim3(map_->keyframe(id)->cam_from_world,
                            it == local_scale.end() ? 1.0 : it->second));
    Eigen::Isometry3d sim_pose = Eigen::Isometry3d::Identity();
    sim_pose.linear() = before.back().rotation;
    sim_pose.translation() = before.back().translation;
    nodes.push_back({id.value, sim_pose, id == loop_id, before.back().scale});
  }
  std::vector<PoseGraphEdge> edges;
  std::set<std::pair<int, int>> have;
  auto add_edge = [&](KeyFrameId a, KeyFrameId b, bool corrected_measure) {
    if (!index.count(a) || !index.count(b) || a == b) return;
    const int i = index[a], j = index[b];
    if (!have.insert({std::min(i, j), std::max(i, j)}).second) return;
    const Sim3 sa = corrected_measure ? before[i] : ToSim3(old_pose[a], 1.0);
    const Sim3 sb = corrected_measure ? before[j] : ToSim3(old_pose[b], 1.0);
    const Sim3 ij = sa * sb.Inverse();
    Eigen::Isometry3d i_from_j = Eigen::Isometry3d::Identity();
    i_from_j.linear() = ij.rotation;
    i_from_j.translation() = ij.translation;
    edges.push_back({i, j, i_from_j, 1.0, ij.scale});
  };
  for (const auto& [a, b] : loop_links) add_edge(a, b, true);
  for (const auto& [id, k] : map_->keyframes()) {
    if (k->parent.valid()) add_edge(id, k->parent, false);
    for (const auto& [other, weight] : k->covisibility) {
      if (weight >= options_.strong_covisibility) add_edge(id, other, false);
    }
  }
  for (const auto& [a, b] : loop_edges_) add_edge(a, b, false);
  add_edge(kf_id, loop_id, true);
  PoseGraphOptions graph_options = options_.pose_graph;
  graph_options.estimate_scale = estimate_scale;
  const PoseGraphResult solved = OptimizePoseGraph(graph_options, nodes, edges);
  std::unordered_map<KeyFrameId, double> length_factor;  // lengths around a keyframe grew by
  if (!solved.success) {
    result->rejected = "pose_graph";
    // The loop-side fusion stands; the moved keyframes stay where the transform put them.
  } else {
    // 5. Write back: poses, and every point moved with its reference keyframe
    // (x' = S_after^-1 * S_before * x; ORB-SLAM2 corrects points the same way).
    std::unordered_map<KeyFrameId, Sim3> new_from_before;
    for (std::size_t n = 0; n < nodes.size(); ++n) {
      const KeyFrameId id(nodes[n].id);
      Sim3 after;
      after.scale = solved.nodes[n].scale;
      after.rotation = Orthonormalized(solved.nodes[n].cam_from_world).linear();
      after.translation = solved.nodes[n].cam_from_world.translation();
      new_from_before[id] = after.Inverse() * before[n];
      map_->mutable_keyframe(id)->cam_from_world = RigidOf(after);
      length_factor[id] = 1.0 / after.scale;
    }
    for (MapPointId id : map_->PointIds()) {
      MapPoint* mp = map_->mutable_point(id);
      const auto by = moved.find(id);
      auto it = new_from_before.find(by != moved.end() && map_->HasKeyFrame(by->second)
                                         ? by->second
                                         : map_->AnchorKeyFrame(*mp));
      if (it == new_from_before.end()) continue;
      mp->position_in_world = it->second * mp->position_in_world;
      map_->UpdateNormalAndDepth(id);
    }
    result->accepted = true;
  }
  loop_edges_.emplace_back(kf_id, loop_id);
  last_loop_ = kf_id;
  groups_.clear();
  if (map_epoch_) ++*map_epoch_;
  for (const auto& [id, k] : map_->keyframes()) {
    auto it = old_pose.find(id);
    if (it == old_pose.end()) continue;
    double factor = 1.0;
    if (const auto f = length_factor.find(id); f != length_factor.end()) {
      factor = f->second;
    } else if (const auto l = local_scale.find(id); l != local_scale.end()) {
      factor = 1.0 / l->second;  // the pose graph failed: moved by the loop transform only
    }
    result->corrections.push_back({id, it->second, k->cam_from_world, factor});
  }
}

}  // namespace evp::slam
