#pragma once
/// Local mapping for one new keyframe (ORB-SLAM's LocalMapping::Run body): cull recent points,
/// triangulate new points with the covisible keyframes, fuse duplicates, local bundle
/// adjustment, cull redundant keyframes.
///
/// Thread: whoever owns the mapping step (the tracker's thread in sync mode, the mapping thread
/// in async mode). Each step takes the map's mutex itself; the bundle adjustment runs on a copy
/// without it.

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/data/map.h"
#include "evp/slam/match/matcher_options.h"
#include "evp/slam/module/map_cleaner.h"
#include "evp/slam/optimize/bundle_adjustment.h"
#include "evp/slam/solve/triangulation.h"

namespace evp::slam {

struct MappingOptions {
  int triangulation_neighbours = 20;  ///< covisible keyframes searched for new points (monocular)
  double min_baseline_ratio = 0.01;   ///< skip a neighbour whose baseline / median depth is below
  double scale_consistency = 1.5;     ///< depth ratio vs octave ratio tolerance, times the scale factor
  TriangulationOptions triangulation;
  int fuse_neighbours = 20;           ///< first-ring keyframes fused with
  int fuse_second_neighbours = 5;     ///< best covisibles of each added as second ring
  double fuse_min_view_cos = 0.5;     ///< fuse: skip points seen under a larger angle
  bool local_ba = true;               ///< run local bundle adjustment
  BundleAdjustmentOptions ba;
  int ba_max_fixed_keyframes = 200;   ///< at most this many fixed keyframes in the local BA
  /// While the map has at most this many keyframes, the "local" BA frees every keyframe but the
  /// root (a global BA while the map is young). 0 = off (ORB-SLAM2), the default. KITTI 07 with
  /// config/sim/slam_kitti.yaml, ATE 0 / 20: sync 0.305 / 0.296 m, paced async median of 5
  /// 0.333 / 0.318 m; rendered flights, sync: indoor 0.0051 / 0.0053, field 0.0585 / 0.0585,
  /// crop rows 0.103 / 0.103, paved square 0.086 / 0.097 m. So it is set for KITTI only.
  int ba_all_free_max_keyframes = 0;
  CullingOptions culling;

  template <class V>
  void Fields(V& v) {
    v("triangulation_neighbours", triangulation_neighbours, "keyframes");
    v("min_baseline_ratio", min_baseline_ratio, "");
    v("scale_consistency", scale_consistency, "");
    v("triangulation", triangulation, "");
    v("fuse_neighbours", fuse_neighbours, "keyframes");
    v("fuse_second_neighbours", fuse_second_neighbours, "keyframes");
    v("fuse_min_view_cos", fuse_min_view_cos, "cosine");
    v("local_ba", local_ba, "");
    v("ba", ba, "");
    v("ba_max_fixed_keyframes", ba_max_fixed_keyframes, "keyframes");
    v("ba_all_free_max_keyframes", ba_all_free_max_keyframes, "keyframes");
    v("culling", culling, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(triangulation_neighbours >= 1, "mapping.triangulation_neighbours >= 1");
    EVP_CONFIG_CHECK(min_baseline_ratio >= 0, "mapping.min_baseline_ratio >= 0");
    EVP_CONFIG_CHECK(scale_consistency >= 1, "mapping.scale_consistency >= 1");
    EVP_CONFIG_CHECK(fuse_neighbours >= 0 && fuse_second_neighbours >= 0, "mapping: fuse sizes >= 0");
    EVP_CONFIG_CHECK(fuse_min_view_cos >= -1 && fuse_min_view_cos <= 1, "mapping.fuse_min_view_cos");
    EVP_CONFIG_CHECK(ba_max_fixed_keyframes >= 1, "mapping.ba_max_fixed_keyframes >= 1");
    EVP_CONFIG_CHECK(ba_all_free_max_keyframes >= 0, "mapping.ba_all_free_max_keyframes >= 0");
    triangulation.Check();
    ba.Check();
    culling.Check();
  }
};

/// What one mapping step did.
struct MappingStats {
  int culled_points = 0;
  int new_points = 0;
  int fused_points = 0;
  int ba_outliers = 0;
  int culled_keyframes = 0;
  bool ba_run = false;
  bool ba_aborted = false;  ///< the bundle adjustment was cut short (new keyframe waiting)
  double duration_ms = 0;       ///< the whole step, wall time
  double cpu_ms = 0;            ///< the whole step, CPU time of the calling thread
  double cull_points_ms = 0;    ///< recent-point culling
  double triangulation_ms = 0;  ///< new points with the covisible keyframes
  double fuse_ms = 0;           ///< duplicate fusion
  double ba_ms = 0;             ///< local bundle adjustment (copy, solve, write back)
  double cull_keyframes_ms = 0; ///< redundant keyframe culling
};

class LocalMapper {
 public:
  LocalMapper(const MappingOptions& options, const MatcherOptions& matcher, Map* map)
      : options_(options), matcher_(matcher), map_(map) {}

  /// Processes keyframe `kf` (already in the map with its observations). `abort_ba` may be set
  /// by another thread to cut the bundle adjustment short. `map_epoch` (may be null) is
  /// incremented by whoever transforms the map; a BA result computed across a change is dropped.
  MappingStats Process(KeyFrameId kf, const std::atomic<bool>* abort_ba,
                       const std::atomic<int64_t>* map_epoch);
  /// Forgets the recent-points list (after a map reset).
  void Reset() { recent_.clear(); }
  /// Registers points created elsewhere (initial map) as recent.
  void AddRecent(MapPointId id) { recent_.push_back(id); }

  /// Runs a bundle adjustment of every keyframe and point (initial map). Caller holds no lock.
  bool GlobalBundleAdjust(int iterations);

 private:
  int CreateNewPoints(KeyFrameId kf);
  int Fuse(KeyFrameId kf);
  int FuseInto(KeyFrameId target, const std::vector<MapPointId>& points);
  bool LocalBundleAdjust(KeyFrameId kf, const std::atomic<bool>* abort,
                         const std::atomic<int64_t>* epoch, int* outliers, bool* aborted);

  MappingOptions options_;
  MatcherOptions matcher_;
  Map* map_;
  std::vector<MapPointId> recent_;
};

/// Builds a BundleProblem of the given free and fixed keyframes and every point they observe
/// (free: points seen by a free keyframe). Caller holds the map lock. Exposed for tests.
BundleProblem MakeBundleProblem(const Map& map, const std::vector<KeyFrameId>& free,
                                const std::vector<KeyFrameId>& fixed,
                                std::vector<std::pair<KeyFrameId, MapPointId>>* observation_ids);

}  // namespace evp::slam
