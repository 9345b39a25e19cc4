#pragma once
/// Frame tracking against the map (ORB-SLAM's Tracking, monocular, after initialisation):
/// constant-velocity motion model, else the reference keyframe, else relocalisation; then the
/// local map by projection; then the keyframe decision.
///
/// The caller holds the map's mutex during Track() and MakeKeyFrame(). One thread.

#include <Eigen/Geometry>

#include <memory>
#include <optional>

#include "evp/common/options.h"
#include "evp/slam/data/frame.h"
#include "evp/slam/data/map.h"
#include "evp/slam/match/matcher_options.h"
#include "evp/slam/module/keyframe_decision.h"
#include "evp/slam/optimize/pose_optimizer.h"
#include "evp/slam/place/keyframe_database.h"
#include "evp/slam/place/place_options.h"
#include "evp/slam/place/vocabulary.h"
#include "evp/slam/solve/pnp.h"

namespace evp::slam {

struct TrackingOptions {
  int motion_min_matches = 20;       ///< motion-model matches below which the search is widened / abandoned
  int reference_min_matches = 15;    ///< reference-keyframe matches required
  int min_pose_inliers = 10;         ///< inliers required after a motion-only optimisation
  int local_map_min_inliers = 30;    ///< local-map inliers below which tracking is lost
  int local_map_min_inliers_relocalized = 50;  ///< the same within max_frames of a relocalisation
  int local_keyframes_max = 80;      ///< local map: at most this many keyframes
  int local_covisibles = 10;         ///< local map: best covisibles added per local keyframe
  double min_view_cos = 0.5;         ///< a point seen under a larger angle than acos(this) to its mean view is skipped
  double distance_margin_min = 0.8;  ///< scale-invariance range widened by these factors
  double distance_margin_max = 1.2;
  float relocalized_radius_multiplier = 3.0f;  ///< local-map search radius right after relocalisation
  int relocalization_candidates = 10;  ///< keyframes tried by relocalisation (best covisibles + most recent)
  int relocalization_min_matches = 15; ///< descriptor matches to a candidate before PnP
  int relocalization_min_inliers = 50; ///< inliers to accept a relocalisation
  PoseOptimizerOptions pose;
  PnpOptions pnp;
  KeyFrameDecisionOptions keyframe;

  template <class V>
  void Fields(V& v) {
    v("motion_min_matches", motion_min_matches, "matches");
    v("reference_min_matches", reference_min_matches, "matches");
    v("min_pose_inliers", min_pose_inliers, "matches");
    v("local_map_min_inliers", local_map_min_inliers, "matches");
    v("local_map_min_inliers_relocalized", local_map_min_inliers_relocalized, "matches");
    v("local_keyframes_max", local_keyframes_max, "keyframes");
    v("local_covisibles", local_covisibles, "keyframes");
    v("min_view_cos", min_view_cos, "cosine");
    v("distance_margin_min", distance_margin_min, "");
    v("distance_margin_max", distance_margin_max, "");
    v("relocalized_radius_multiplier", relocalized_radius_multiplier, "");
    v("relocalization_candidates", relocalization_candidates, "keyframes");
    v("relocalization_min_matches", relocalization_min_matches, "matches");
    v("relocalization_min_inliers", relocalization_min_inliers, "matches");
    v("pose", pose, "");
    v("pnp", pnp, "");
    v("keyframe", keyframe, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(motion_min_matches >= 4 && reference_min_matches >= 4, "tracking: min matches >= 4");
    EVP_CONFIG_CHECK(min_pose_inliers >= 3, "tracking.min_pose_inliers >= 3");
    EVP_CONFIG_CHECK(local_map_min_inliers >= 3 && local_map_min_inliers_relocalized >= 3,
                     "tracking: local map inliers >= 3");
    EVP_CONFIG_CHECK(local_keyframes_max >= 1 && local_covisibles >= 0, "tracking: local map sizes");
    EVP_CONFIG_CHECK(min_view_cos >= -1 && min_view_cos <= 1, "tracking.min_view_cos in [-1, 1]");
    EVP_CONFIG_CHECK(distance_margin_min > 0 && distance_margin_min <= 1 && distance_margin_max >= 1,
                     "tracking: distance margins");
    EVP_CONFIG_CHECK(relocalized_radius_multiplier >= 1, "tracking.relocalized_radius_multiplier >= 1");
    EVP_CONFIG_CHECK(relocalization_candidates >= 1, "tracking.relocalization_candidates >= 1");
    EVP_CONFIG_CHECK(relocalization_min_matches >= 4 && relocalization_min_inliers >= 4,
                     "tracking: relocalization thresholds >= 4");
    pose.Check();
    pnp.Check();
    keyframe.Check();
  }
};

/// The pose with its rotation projected onto SO(3) (nearest rotation, SVD). Poses coming
/// back from solvers are re-projected before they are stored or composed.
Eigen::Isometry3d Orthonormalized(const Eigen::Isometry3d& pose);

/// How a frame was tracked.
enum class TrackOutcome { kOk, kRelocalized, kLost };

class Tracker {
 public:
  Tracker(const TrackingOptions& options, const MatcherOptions& matcher, Map* map)
      : options_(options), matcher_(matcher), map_(map) {}

  /// Starts tracking from an initialised map: `frame` is the last frame (with pose and points),
  /// `keyframe` the keyframe made from it.
  void Start(const Frame& frame, KeyFrameId keyframe);
  /// Tracks `frame` (features set): fills its pose, points and reference keyframe.
  TrackOutcome Track(Frame* frame);
  /// The keyframe decision for `frame` (just tracked OK): insert, interrupt a busy mapper, none.
  KeyFrameAction DecideKeyFrame(const Frame& frame, bool mapping_idle) const;
  /// True if `frame` (just tracked OK) should become a keyframe.
  bool NeedKeyFrame(const Frame& frame, bool mapping_idle) const {
    return DecideKeyFrame(frame, mapping_idle) == KeyFrameAction::kInsert;
  }
  /// Builds a keyframe from `frame`, adds it with its observations to the map (caller holds the
  /// lock), makes it the reference. Returns its id.
  KeyFrameId InsertKeyFrame(Frame* frame);
  /// The map was moved by a similarity (scale s, new_from_old): moves the tracker's state along.
  void ApplySimilarity(double scale, const Eigen::Isometry3d& new_from_old);
  /// Keyframe `kf` moved from `old_cam_from_world` to `new_cam_from_world` (a loop correction):
  /// if it is the last frame's reference, the last frame moves with it (ORB-SLAM2 re-expresses
  /// the last frame relative to its reference keyframe at each frame). `scale`: lengths around
  /// the keyframe grew by this factor (a Sim(3) loop); the offset from the reference and the
  /// motion model's translation grow with them.
  void ApplyKeyFrameCorrection(KeyFrameId kf, const Eigen::Isometry3d& old_cam_from_world,
                               const Eigen::Isometry3d& new_cam_from_world, double scale = 1.0);
  /// Adds bag-of-words relocalisation over the whole map (ORB-SLAM2 Tracking::Relocalization)
  /// to the local candidates. The pointers must outlive the tracker and are read under the
  /// map's mutex (as Track() is called); null disables it.
  void SetPlaceRecognition(const Vocabulary* vocabulary, const KeyFrameDatabase* database,
                           const PlaceOptions& options) {
    vocabulary_ = vocabulary;
    database_ = database;
    place_ = options;
  }

  bool lost() const { return lost_; }
  KeyFrameId reference_keyframe() const { return reference_; }
  int last_inliers() const { return last_inliers_; }
  /// Which step produced the last pose: "motion", "reference", "relocalization", "none".
  const char* last_method() const { return last_method_; }
  /// Which candidates the last successful relocalisation came from: "local" (reference,
  /// covisible and recent keyframes) or "bow" (the keyframe database).
  const char* last_relocalization_source() const { return last_relocalization_source_; }

 private:
  bool TrackWithMotionModel(Frame* frame);
  bool TrackReferenceKeyFrame(Frame* frame);
  bool Relocalize(Frame* frame);
  /// Distance from the last keyframe (else the reference one) to `frame`'s centre over the
  /// median depth of its inlier points; infinity when either is unknown.
  double BaselineDepthRatio(const Frame& frame) const;
  /// Local map search and optimisation; returns the inlier count.
  int TrackLocalMap(Frame* frame, float radius_multiplier);
  /// Pose optimisation on the frame's current matches; drops outliers. Returns inliers.
  int OptimizeFramePose(Frame* frame, bool drop_outliers);
  void UpdateLocalKeyFrames(const Frame& frame, std::vector<KeyFrameId>* local,
                            KeyFrameId* best) const;

  TrackingOptions options_;
  MatcherOptions matcher_;
  Map* map_;
  Frame last_;
  std::optional<Eigen::Isometry3d> velocity_;  ///< cur_from_last of the last step
  KeyFrameId reference_;
  KeyFrameId last_keyframe_;
  FrameId last_keyframe_frame_;
  FrameId last_relocalization_frame_{-1000000};
  bool lost_ = false;
  int last_inliers_ = 0;
  const char* last_method_ = "none";
  const char* last_relocalization_source_ = "none";
  const Vocabulary* vocabulary_ = nullptr;
  const KeyFrameDatabase* database_ = nullptr;
  PlaceOptions place_;
};

}  // namespace evp::slam
