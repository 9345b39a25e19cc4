#include "evp/slam/module/tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/SVD>

#include "evp/slam/match/bow_matcher.h"
#include "evp/slam/match/brute_force_matcher.h"
#include "evp/slam/match/projection_matcher.h"

namespace evp::slam {
namespace {

cv::Mat DescriptorRows(const std::vector<const uint8_t*>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), 32, CV_8U);
  for (int i = 0; i < m.rows; ++i) std::copy(rows[i], rows[i] + 32, m.ptr<uint8_t>(i));
  return m;
}

}  // namespace

void Tracker::Start(const Frame& frame, KeyFrameId keyframe) {
  last_ = frame;
  velocity_.reset();
  reference_ = keyframe;
  last_keyframe_ = keyframe;
  last_keyframe_frame_ = frame.id;
  lost_ = false;
}

TrackOutcome Tracker::Track(Frame* frame) {
  frame->reference_keyframe = reference_;
  // Points of the last frame may have been fused or erased by local mapping.
  for (auto& id : last_.points) {
    if (id.valid()) id = map_->Resolve(id);
  }
  bool ok = false;
  TrackOutcome outcome = TrackOutcome::kOk;
  if (!lost_) {
    if (velocity_) ok = TrackWithMotionModel(frame);
    if (!ok) ok = TrackReferenceKeyFrame(frame);
  }
  if (!ok) {
    ok = Relocalize(frame);
    if (ok) outcome = TrackOutcome::kRelocalized;
  }
  if (ok) {
    const bool recent_reloc =
        frame->id.value - last_relocalization_frame_.value < options_.keyframe.max_frames;
    const int inliers =
        TrackLocalMap(frame, recent_reloc && outcome == TrackOutcome::kRelocalized
                                 ? options_.relocalized_radius_multiplier
                                 : 1.0f);
    last_inliers_ = inliers;
    const int needed = recent_reloc ? options_.local_map_min_inliers_relocalized
                                    : options_.local_map_min_inliers;
    ok = inliers >= needed;
  }
  if (!ok) {
    lost_ = true;
    velocity_.reset();
    frame->cam_from_world.reset();
    last_method_ = "none";
    return TrackOutcome::kLost;
  }
  lost_ = false;
  if (last_.cam_from_world) {
    velocity_ = Orthonormalized(*frame->cam_from_world * last_.cam_from_world->inverse());
  }
  if (outcome == TrackOutcome::kRelocalized) last_relocalization_frame_ = frame->id;
  // Outliers do not propagate to the next frame.
  for (int i = 0; i < frame->size(); ++i) {
    if (frame->outlier[i]) {
      frame->points[i] = MapPointId();
      frame->outlier[i] = false;
    }
  }
  last_ = *frame;
  return outcome;
}

Eigen::Isometry3d Orthonormalized(const Eigen::Isometry3d& pose) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(pose.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
    d(2, 2) = -1;
    r = svd.matrixU() * d * svd.matrixV().transpose();
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = r;
  out.translation() = pose.translation();
  return out;
}

int Tracker::OptimizeFramePose(Frame* frame, bool drop_outliers) {
  std::vector<PoseObservation> obs;
  std::vector<int> index;
  const auto& f = *frame->features;
  for (int i = 0; i < frame->size(); ++i) {
    const MapPoint* mp = map_->point(frame->points[i]);
    if (!mp) {
      frame->points[i] = MapPointId();
      continue;
    }
    const auto& kp = f.keypoint(i);
    obs.push_back({mp->position_in_world, Eigen::Vector2d(kp.pt.x, kp.pt.y),
                   f.scales().inv_sigma2[kp.octave]});
    index.push_back(i);
  }
  const auto res = OptimizePose(options_.pose, f.intrinsics(), *frame->cam_from_world, obs,
                                nullptr, frame->gravity ? &*frame->gravity : nullptr);
  if (!res) return 0;
  frame->cam_from_world = Orthonormalized(res->cam_from_world);
  int inliers = 0;
  for (std::size_t k = 0; k < index.size(); ++k) {
    const int i = index[k];
    if (res->outliers[k]) {
      if (drop_outliers) {
        frame->points[i] = MapPointId();
        frame->outlier[i] = false;
      } else {
        frame->outlier[i] = true;
      }
    } else {
      frame->outlier[i] = false;
      ++inliers;
    }
  }
  return inliers;
}

bool Tracker::TrackWithMotionModel(Frame* frame) {
  const auto& f = *frame->features;
  const auto& lf = *last_.features;
  const Eigen::Isometry3d predicted = Orthonormalized(*velocity_ * *last_.cam_from_world);
  std::vector<ProjectionQuery> queries;
  std::vector<const uint8_t*> descriptors;
  std::vector<MapPointId> ids;
  for (int i = 0; i < last_.size(); ++i) {
    const MapPoint* mp = map_->point(last_.points[i]);
    if (!mp) continue;
    const Eigen::Vector3d pc = predicted * mp->position_in_world;
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d uv = f.intrinsics().Project(pc);
    if (!f.bounds().Contains(uv.x(), uv.y())) continue;
    const auto& kp = lf.keypoint(i);
    queries.push_back(MakeLastFrameQuery(matcher_, f.scales(), static_cast<float>(uv.x()),
                                         static_cast<float>(uv.y()), kp.octave, kp.angle));
    descriptors.push_back(lf.descriptor(i));
    ids.push_back(mp->id);
  }
  if (queries.empty()) return false;
  const cv::Mat desc = DescriptorRows(descriptors);
  std::vector<int> matches;
  int n = SearchByProjectionFromLastFrame(matcher_, queries, desc, f.view(), nullptr, &matches);
  if (n < options_.motion_min_matches) {
    for (auto& q : queries) q.radius_px *= 2.0f;
    n = SearchByProjectionFromLastFrame(matcher_, queries, desc, f.view(), nullptr, &matches);
  }
  if (n < options_.motion_min_matches) return false;
  std::fill(frame->points.begin(), frame->points.end(), MapPointId());
  for (std::size_t q = 0; q < matches.size(); ++q) {
    if (matches[q] >= 0) frame->points[matches[q]] = ids[q];
  }
  frame->cam_from_world = predicted;
  const int inliers = OptimizeFramePose(frame, true);
  last_method_ = "motion";
  return inliers >= options_.min_pose_inliers;
}

bool Tracker::TrackReferenceKeyFrame(Frame* frame) {
  const KeyFrame* kf = map_->keyframe(reference_);
  if (!kf || !last_.cam_from_world) return false;
  std::vector<bool> mask(kf->points.size());
  for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = map_->HasPoint(kf->points[i]);
  std::vector<int> matches;
  const int n = MatchBruteForce(matcher_, kf->features->view(), mask, frame->features->view(),
                                &matches);
  if (n < options_.reference_min_matches) return false;
  std::fill(frame->points.begin(), frame->points.end(), MapPointId());
  for (std::size_t q = 0; q < matches.size(); ++q) {
    if (matches[q] >= 0) frame->points[matches[q]] = kf->points[q];
  }
  frame->cam_from_world = *last_.cam_from_world;
  const int inliers = OptimizeFramePose(frame, true);
  last_method_ = "reference";
  return inliers >= options_.min_pose_inliers;
}

bool Tracker::Relocalize(Frame* frame) {
  // Candidates: the reference keyframe's best covisibles, then the most recent keyframes
  // (matched by brute force), then the keyframe database's over the whole map (matched by BoW).
  struct Candidate {
    KeyFrameId id;
    bool bow;
  };
  std::vector<Candidate> candidates;
  auto known = [&](KeyFrameId id) {
    for (const auto& c : candidates) {
      if (c.id == id) return true;
    }
    return false;
  };
  int local_count = 0;
  auto add = [&](KeyFrameId id) {
    if (local_count < options_.relocalization_candidates && map_->HasKeyFrame(id) && !known(id)) {
      candidates.push_back({id, false});
      ++local_count;
    }
  };
  add(reference_);
  for (KeyFrameId id : map_->BestCovisibles(reference_, options_.relocalization_candidates)) add(id);
  const auto ids = map_->KeyFrameIds();
  for (auto it = ids.rbegin(); it != ids.rend(); ++it) add(*it);

  const auto& f = *frame->features;
  BowVector bow;
  FeatureVector bow_features;
  if (vocabulary_ && database_) {
    vocabulary_->Transform(f.descriptors(), &bow, &bow_features, place_.direct_index_level);
    for (KeyFrameId id : database_->RelocalizationCandidates(bow, *map_, place_.query)) {
      if (!known(id) && database_->Get(id)) candidates.push_back({id, true});
    }
  }
  for (const Candidate& cand : candidates) {
    const KeyFrame* kf = map_->keyframe(cand.id);
    std::vector<bool> mask(kf->points.size());
    for (std::size_t i = 0; i < mask.size(); ++i) mask[i] = map_->HasPoint(kf->points[i]);
    std::vector<int> matches;
    if (cand.bow) {
      if (SearchByBoW(matcher_, place_.bow_ratio, place_.bow_check_orientation,
                      kf->features->view(), database_->Get(cand.id)->features, mask, f.view(),
                      bow_features, &matches) < place_.relocalization_min_matches) {
        continue;
      }
    } else if (MatchBruteForce(matcher_, kf->features->view(), mask, f.view(), &matches) <
               options_.relocalization_min_matches) {
      continue;
    }
    std::vector<Eigen::Vector3d> pw;
    std::vector<Eigen::Vector2d> px;
    std::vector<double> sigma;
    std::vector<std::pair<int, MapPointId>> pairs;
    for (std::size_t q = 0; q < matches.size(); ++q) {
      if (matches[q] < 0) continue;
      const auto& kp = f.keypoint(matches[q]);
      pw.push_back(map_->point(kf->points[q])->position_in_world);
      px.emplace_back(kp.pt.x, kp.pt.y);
      sigma.push_back(f.scales().scale[kp.octave]);
      pairs.emplace_back(matches[q], kf->points[q]);
    }
    const auto pnp = SolvePnpRansac(options_.pnp, f.intrinsics(), pw, px, sigma,
                                    static_cast<uint32_t>(frame->id.value));
    if (!pnp) continue;
    std::fill(frame->points.begin(), frame->points.end(), MapPointId());
    std::fill(frame->outlier.begin(), frame->outlier.end(), false);
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (pnp->inliers[k]) frame->points[pairs[k].first] = pairs[k].second;
    }
    frame->cam_from_world = Orthonormalized(pnp->cam_from_world);
    int inliers = OptimizeFramePose(frame, true);
    if (inliers < options_.min_pose_inliers) continue;
    reference_ = cand.id;
    frame->reference_keyframe = cand.id;
    // The local map search with a wide radius decides (TrackLocalMap's threshold).
    if (inliers < options_.relocalization_min_inliers) {
      inliers = TrackLocalMap(frame, options_.relocalized_radius_multiplier);
    }
    if (inliers >= options_.relocalization_min_inliers) {
      last_method_ = "relocalization";
      last_relocalization_source_ = cand.bow ? "bow" : "local";
      return true;
    }
  }
  frame->cam_from_world.reset();
  std::fill(frame->points.begin(), frame->points.end(), MapPointId());
  return false;
}

void Tracker::UpdateLocalKeyFrames(const Frame& frame, std::vector<KeyFrameId>* local,
                                   KeyFrameId* best) const {
  std::unordered_map<KeyFrameId, int> counts;
  for (int i = 0; i < frame.size(); ++i) {
    if (frame.outlier[i]) continue;
    const MapPoint* mp = map_->point(frame.points[i]);
    if (!mp) continue;
    for (const auto& obs : mp->observations) ++counts[obs.first];
  }
  std::vector<std::pair<int, KeyFrameId>> sorted;
  for (const auto& [id, c] : counts) sorted.emplace_back(c, id);
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second > b.second;
  });
  std::unordered_set<KeyFrameId> seen;
  local->clear();
  *best = sorted.empty() ? KeyFrameId() : sorted.front().second;
  for (const auto& e : sorted) {
    if (seen.insert(e.second).second) local->push_back(e.second);
  }
  const std::size_t first_ring = local->size();
  for (std::size_t k = 0; k < first_ring; ++k) {
    if ((int)local->size() >= options_.local_keyframes_max) break;
    const KeyFrame* kf = map_->keyframe((*local)[k]);
    for (KeyFrameId n : map_->BestCovisibles(kf->id, options_.local_covisibles)) {
      if (seen.insert(n).second) {
        local->push_back(n);
        break;  // ORB-SLAM adds one new neighbour per keyframe
      }
    }
    for (KeyFrameId c : kf->children) {
      if (map_->HasKeyFrame(c) && seen.insert(c).second) {
        local->push_back(c);
        break;
      }
    }
    if (map_->HasKeyFrame(kf->parent) && seen.insert(kf->parent).second) {
      local->push_back(kf->parent);
    }
  }
}

int Tracker::TrackLocalMap(Frame* frame, float radius_multiplier) {
  std::vector<KeyFrameId> local;
  KeyFrameId best;
  UpdateLocalKeyFrames(*frame, &local, &best);
  if (best.valid()) {
    reference_ = best;
    frame->reference_keyframe = best;
  }
  // Points already matched are visible; the others are projected.
  std::unordered_set<MapPointId> seen;
  std::vector<bool> taken(frame->size(), false);
  for (int i = 0; i < frame->size(); ++i) {
    if (!frame->points[i].valid()) continue;
    if (MapPoint* mp = map_->mutable_point(frame->points[i])) {
      seen.insert(mp->id);
      taken[i] = true;
      if (!frame->outlier[i]) ++mp->visible;
    }
  }
  const auto& f = *frame->features;
  const Eigen::Isometry3d& cw = *frame->cam_from_world;
  const Eigen::Vector3d center = cw.inverse().translation();
  std::vector<ProjectionQuery> queries;
  std::vector<const uint8_t*> descriptors;
  std::vector<MapPointId> ids;
  for (KeyFrameId kf_id : local) {
    const KeyFrame* kf = map_->keyframe(kf_id);
    if (!kf) continue;
    for (MapPointId id : kf->points) {
      if (!id.valid() || !seen.insert(id).second) continue;
      MapPoint* mp = map_->mutable_point(id);
      if (!mp || mp->descriptor.empty()) continue;
      const Eigen::Vector3d pc = cw * mp->position_in_world;
      if (pc.z() <= 0) continue;
      const Eigen::Vector2d uv = f.intrinsics().Project(pc);
      if (!f.bounds().Contains(uv.x(), uv.y())) continue;
      const Eigen::Vector3d ray = mp->position_in_world - center;
      const double dist = ray.norm();
      if (dist < options_.distance_margin_min * mp->min_distance ||
          dist > options_.distance_margin_max * mp->max_distance) {
        continue;
      }
      const double view_cos = ray.dot(mp->normal) / dist;
      if (view_cos < options_.min_view_cos) continue;
      ++mp->visible;
      const int level = f.scales().PredictLevel(dist, mp->max_distance);
      queries.push_back(MakeLocalMapQuery(matcher_, f.scales(), static_cast<float>(uv.x()),
                                          static_cast<float>(uv.y()), level,
                                          static_cast<float>(view_cos), radius_multiplier));
      descriptors.push_back(mp->descriptor.ptr<uint8_t>(0));
      ids.push_back(id);
    }
  }
  if (!queries.empty()) {
    std::vector<int> matches;
    SearchByProjection(matcher_, queries, DescriptorRows(descriptors), f.view(), &taken, &matches);
    for (std::size_t q = 0; q < matches.size(); ++q) {
      if (matches[q] >= 0 && !frame->points[matches[q]].valid()) {
        frame->points[matches[q]] = ids[q];
        frame->outlier[matches[q]] = false;
      }
    }
  }
  const int inliers = OptimizeFramePose(frame, false);
  for (int i = 0; i < frame->size(); ++i) {
    if (frame->outlier[i]) continue;
    if (MapPoint* mp = map_->mutable_point(frame->points[i])) ++mp->found;
  }
  return inliers;
}

KeyFrameAction Tracker::DecideKeyFrame(const Frame& frame, bool mapping_idle) const {
  KeyFrameDecisionInput in;
  in.frames_since_keyframe = frame.id.value - last_keyframe_frame_.value;
  in.frames_since_relocalization = frame.id.value - last_relocalization_frame_.value;
  in.num_keyframes = map_->NumKeyFrames();
  in.mapping_idle = mapping_idle;
  in.tracked_inliers = last_inliers_;
  in.reference_points =
      map_->TrackedPoints(reference_, KeyFrameMinObservations(in.num_keyframes, options_.keyframe));
  // Only when the baseline rule is on: it walks the frame's points, on the tracking path.
  if (options_.keyframe.min_baseline_depth_ratio > 0) {
    in.baseline_depth_ratio = BaselineDepthRatio(frame);
  }
  return evp::slam::DecideKeyFrame(in, options_.keyframe);
}

double Tracker::BaselineDepthRatio(const Frame& frame) const {
  const double unknown = std::numeric_limits<double>::infinity();
  const KeyFrame* last = map_->keyframe(last_keyframe_);
  if (!last) last = map_->keyframe(reference_);
  if (!last || !frame.cam_from_world) return unknown;
  const Eigen::Isometry3d& cw = *frame.cam_from_world;
  std::vector<double> depths;
  depths.reserve(frame.points.size());
  for (int i = 0; i < frame.size(); ++i) {
    if (frame.outlier[i]) continue;
    if (const MapPoint* mp = map_->point(frame.points[i])) {
      const double z = (cw * mp->position_in_world).z();
      if (z > 0) depths.push_back(z);
    }
  }
  if (depths.empty()) return unknown;
  auto mid = depths.begin() + depths.size() / 2;
  std::nth_element(depths.begin(), mid, depths.end());
  const Eigen::Vector3d center = cw.inverse().translation();
  const Eigen::Vector3d last_center = last->cam_from_world.inverse().translation();
  return (center - last_center).norm() / *mid;
}

KeyFrameId Tracker::InsertKeyFrame(Frame* frame) {
  auto kf = std::make_unique<KeyFrame>();
  kf->frame_id = frame->id;
  kf->utime_us = frame->utime_us;
  kf->features = frame->features;
  kf->cam_from_world = Orthonormalized(*frame->cam_from_world);
  kf->gravity = frame->gravity;
  kf->points.assign(frame->size(), MapPointId());
  const KeyFrameId id = map_->AddKeyFrame(std::move(kf));
  for (int i = 0; i < frame->size(); ++i) {
    if (frame->outlier[i] || !map_->HasPoint(frame->points[i])) continue;
    if (map_->point(frame->points[i])->observations.count(id)) continue;
    map_->AddObservation(id, i, frame->points[i]);
    map_->UpdatePoint(frame->points[i]);
  }
  map_->UpdateConnections(id);
  reference_ = id;
  last_keyframe_ = id;
  last_keyframe_frame_ = frame->id;
  frame->reference_keyframe = id;
  last_.reference_keyframe = id;
  return id;
}

void Tracker::ApplySimilarity(double s, const Eigen::Isometry3d& new_from_old) {
  auto move = [&](Eigen::Isometry3d* cw) {
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear() = cw->linear() * new_from_old.linear().transpose();
    out.translation() = s * cw->translation() - out.linear() * new_from_old.translation();
    *cw = out;
  };
  if (last_.cam_from_world) move(&*last_.cam_from_world);
  if (velocity_) velocity_->translation() *= s;
}

void Tracker::ApplyKeyFrameCorrection(KeyFrameId kf, const Eigen::Isometry3d& old_cam_from_world,
                                      const Eigen::Isometry3d& new_cam_from_world, double scale) {
  if (!last_.cam_from_world || last_.reference_keyframe != kf) return;
  // cam_from_world' = cam_from_ref * ref'_from_world, cam_from_ref's translation scaled.
  Eigen::Isometry3d cam_from_ref = *last_.cam_from_world * old_cam_from_world.inverse();
  cam_from_ref.translation() *= scale;
  last_.cam_from_world = Orthonormalized(cam_from_ref * new_cam_from_world);
  if (velocity_) velocity_->translation() *= scale;
}

}  // namespace evp::slam
