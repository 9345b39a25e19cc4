#pragma once
/// Loop closing for one new keyframe (ORB-SLAM2's LoopClosing::Run body): detection with the
/// keyframe database (covisibility minimum score, group consistency over consecutive
/// keyframes), the relative transform, loop fusion, essential-graph optimisation and point
/// correction.
///
/// The transform is SE(3) with the scale fixed to 1 when the map is metric (telemetry: scale set
/// at initialisation and kept by the height corrections of WorldAligner), and Sim(3) when it is
/// not (`scale: auto`): then the loop also measures the scale drift, and the essential graph is
/// a Sim(3) graph (ORB-SLAM2's monocular loop closing). The transform, as ORB-SLAM's
/// Sim3Solver + SearchBySim3 + SearchByProjection: 3D-3D pairs of map points matched by BoW
/// between the two keyframes, RANSAC over minimal sets of 3 with Umeyama and ORB-SLAM's
/// reprojection test in both keyframes, a guided projection search of the loop keyframe's local
/// map, a refit on every pair that reprojects, and then a resection of the current keyframe over
/// every loop point it matched, with the scale from depth ratios (loop_resection.h; in place of
/// ORB-SLAM's OptimizeSim3, whose reprojection-only scale is ill-conditioned between two views
/// from nearly the same place). On the loop test flight the 3D-3D fit alone moved the current
/// keyframe 0.61 m without telemetry (0.24 m with), several times the drift; the resection moves
/// it 0.15 m (0.12 m). It starts from the 3D-3D fit: a resection from the loop keyframe's pose
/// and its points alone once fell into the tilt/shift ambiguity of a planar patch.
///
/// Known limitation: over periodic ground (crop rows, 0.75 m period) the fit can lock onto a
/// solution shifted by one period (seen once: a 0.86 m correction that doubled the ATE), which is
/// one reason loop closing is off by default (`loop.enabled`).
///
/// Thread: the loop-closing thread (async) or the tracker's thread after local mapping (sync).
/// Process() takes the map's mutex for the whole correction (ORB-SLAM stops local mapping).

#include <Eigen/Geometry>

#include <atomic>
#include <set>
#include <string>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/data/map.h"
#include "evp/slam/match/matcher_options.h"
#include "evp/slam/loop/loop_resection.h"
#include "evp/slam/optimize/pose_graph.h"
#include "evp/slam/solve/sim3.h"
#include "evp/slam/place/keyframe_database.h"
#include "evp/slam/place/place_options.h"
#include "evp/slam/place/vocabulary.h"

namespace evp::slam {

/// Options of loop closing (defaults: ORB-SLAM2's constants).
struct LoopOptions {
  bool enabled = false;               ///< needs place.enabled (the vocabulary)
  int min_keyframes = 10;             ///< no detection before the map has this many keyframes
  int min_keyframes_since_loop = 10;  ///< keyframe ids between two loops, at least
  int consistency = 3;                ///< consecutive keyframes whose candidate groups agree
  int min_keyframe_gap = 20;          ///< candidates at least this many keyframe ids older
  int min_bow_matches = 20;           ///< 3D-3D matches by BoW to a candidate
  int ransac_iterations = 300;        ///< RANSAC iterations of the transform, count
  double reprojection_chi2 = 9.21;    ///< pair inlier: reprojection error chi2 (2 dof, 99 %) in both keyframes
  int min_ransac_inliers = 20;        ///< RANSAC inliers of the transform
  int min_total_inliers = 40;         ///< inliers after the guided search of the loop's local map
  float guided_radius_multiplier = 3.0f;  ///< guided search window, times the local-map radius
  int strong_covisibility = 100;      ///< essential graph: covisibility edges of this weight and up
  /// Loop fusion skips points seen under a larger angle from their mean viewing direction
  /// (ORB-SLAM2's Fuse: 60 deg), cosine.
  double fuse_min_view_cos = 0.5;
  /// A loop whose correction moves the current keyframe farther than max_correction_m plus
  /// max_correction_path_fraction of the path flown since the loop keyframe (along the
  /// keyframes) is rejected as implausible ("implausible_correction"): the metric map drifts far
  /// less than that, and a texture that repeats (floor tiles, crop rows) can yield a transform
  /// one period off. Map units (m with telemetry); a fraction of the path, 0-1.
  double max_correction_m = 0.3;
  double max_correction_path_fraction = 0.01;
  /// The loop transform's scale: "auto" = Sim(3) when the map is not metric (no telemetry),
  /// SE(3) when it is; "fixed" = always SE(3); "estimated" = always Sim(3).
  std::string scale = "auto";
  LoopResectionOptions resection;  ///< the transform's refinement (loop_resection.h)
  PoseGraphOptions pose_graph;  ///< its estimate_scale is set per loop from `scale`

  template <class V>
  void Fields(V& v) {
    v("enabled", enabled, "");
    v("min_keyframes", min_keyframes, "keyframes");
    v("min_keyframes_since_loop", min_keyframes_since_loop, "keyframes");
    v("consistency", consistency, "keyframes");
    v("min_keyframe_gap", min_keyframe_gap, "keyframes");
    v("min_bow_matches", min_bow_matches, "matches");
    v("ransac_iterations", ransac_iterations, "count");
    v("reprojection_chi2", reprojection_chi2, "chi2");
    v("min_ransac_inliers", min_ransac_inliers, "matches");
    v("min_total_inliers", min_total_inliers, "matches");
    v("guided_radius_multiplier", guided_radius_multiplier, "");
    v("strong_covisibility", strong_covisibility, "points");
    v("fuse_min_view_cos", fuse_min_view_cos, "cosine");
    v("max_correction_m", max_correction_m, "m");
    v("max_correction_path_fraction", max_correction_path_fraction, "fraction");
    v("scale", scale, "auto|fixed|estimated");
    v("resection", resection, "");
    v("pose_graph", pose_graph, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(min_keyframes >= 2, "loop.min_keyframes >= 2");
    EVP_CONFIG_CHECK(min_keyframes_since_loop >= 0, "loop.min_keyframes_since_loop >= 0");
    EVP_CONFIG_CHECK(consistency >= 0, "loop.consistency >= 0");
    EVP_CONFIG_CHECK(min_keyframe_gap >= 1, "loop.min_keyframe_gap >= 1");
    EVP_CONFIG_CHECK(min_bow_matches >= 4 && min_ransac_inliers >= 3 && min_total_inliers >= 3,
                     "loop: match thresholds >= 4");
    EVP_CONFIG_CHECK(guided_radius_multiplier >= 1, "loop.guided_radius_multiplier >= 1");
    EVP_CONFIG_CHECK(ransac_iterations >= 1, "loop.ransac_iterations >= 1");
    EVP_CONFIG_CHECK(reprojection_chi2 > 0, "loop.reprojection_chi2 > 0");
    EVP_CONFIG_CHECK(strong_covisibility >= 1, "loop.strong_covisibility >= 1");
    EVP_CONFIG_CHECK(fuse_min_view_cos >= -1 && fuse_min_view_cos <= 1,
                     "loop.fuse_min_view_cos in [-1, 1]");
    EVP_CONFIG_CHECK(max_correction_m >= 0 && max_correction_path_fraction >= 0,
                     "loop.max_correction_m and max_correction_path_fraction >= 0");
    EVP_CONFIG_CHECK(scale == "auto" || scale == "fixed" || scale == "estimated",
                     "loop.scale must be auto, fixed or estimated");
    resection.Check();
    pose_graph.Check();
  }
};

/// What one loop-closing step did.
struct LoopResult {
  bool candidates = false;  ///< the database returned loop candidates
  bool detected = false;    ///< a candidate group was consistent long enough
  bool accepted = false;    ///< a loop was closed (map corrected)
  std::string rejected;     ///< why a detected loop was not closed
  KeyFrameId current, loop;
  int inliers = 0;              ///< matches supporting the transform
  int fused = 0;                ///< map points fused across the loop
  double correction_m = 0;      ///< how far the current keyframe moved, m (map units)
  double scale = 1.0;           ///< the loop transform's scale (1 for SE(3))
  double duration_ms = 0;       ///< the whole step, wall time
  /// Every keyframe's pose before and after (for the tracker's last frame), and the factor by
  /// which lengths around it grew (1 unless the loop was Sim(3)).
  struct Correction {
    KeyFrameId kf;
    Eigen::Isometry3d old_cam_from_world, new_cam_from_world;
    double scale = 1.0;
  };
  std::vector<Correction> corrections;
};

class LoopCloser {
 public:
  /// The pointers must outlive the closer; the database and the map are used under the map's
  /// mutex. `map_epoch` (may be null) is incremented when the map is corrected, so that a
  /// bundle adjustment computed across the change is dropped.
  LoopCloser(const LoopOptions& options, const PlaceOptions& place, const MatcherOptions& matcher,
             Map* map, const Vocabulary* vocabulary, const KeyFrameDatabase* database,
             std::atomic<int64_t>* map_epoch)
      : options_(options), place_(place), matcher_(matcher), map_(map), vocabulary_(vocabulary),
        database_(database), map_epoch_(map_epoch) {}

  /// Looks for a loop at keyframe `kf` (in the map and the database) and closes it. When a
  /// loop is closed, its corrections are also appended to `corrections` (may be null) before
  /// the map's mutex is released, so that the tracker sees the corrected map and the
  /// correction of its last frame together.
  /// `metric_map`: the map has a metric scale (decides the transform for `scale: auto`).
  LoopResult Process(KeyFrameId kf, std::vector<LoopResult::Correction>* corrections = nullptr,
                     bool metric_map = true);
  /// Forgets the consistency groups and loop edges (after a map reset).
  void Reset();

 private:
  struct Group {
    std::set<KeyFrameId> keyframes;
    int consistency = 0;
  };
  std::vector<KeyFrameId> Detect(KeyFrameId kf, LoopResult* result);
  /// Pose of `kf` in the map of `candidate`; fills the keypoint -> loop point matches.
  /// The similarity loop_from_current (current map frame -> the loop's), scale 1 unless
  /// `estimate_scale`.
  bool ComputeTransform(KeyFrameId kf, KeyFrameId candidate, bool estimate_scale,
                        Sim3* loop_from_current, std::vector<MapPointId>* matches,
                        std::vector<MapPointId>* loop_points, int* inliers, std::string* why);
  void Correct(KeyFrameId kf, KeyFrameId loop, const Sim3& loop_from_current, bool estimate_scale,
               const std::vector<MapPointId>& matches, const std::vector<MapPointId>& loop_points,
               LoopResult* result);
  int FuseInto(KeyFrameId target, const std::vector<MapPointId>& points);
  /// Length of the path through the keyframes with ids in [from, to], in id order.
  double PathLength(KeyFrameId from, KeyFrameId to) const;

  LoopOptions options_;
  PlaceOptions place_;
  MatcherOptions matcher_;
  Map* map_;
  const Vocabulary* vocabulary_;
  const KeyFrameDatabase* database_;
  std::atomic<int64_t>* map_epoch_;
  std::vector<Group> groups_;
  KeyFrameId last_loop_;
  std::vector<std::pair<KeyFrameId, KeyFrameId>> loop_edges_;
};

}  // namespace evp::slam
