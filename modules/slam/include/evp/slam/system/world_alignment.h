#pragma once
/// Metric scale and a gravity-aligned world frame from telemetry: height above ground (range
/// sensor, else baro altitude) and attitude world_from_body.
///
/// At initialisation the map (first camera frame, arbitrary scale) is rotated so that z is up
/// (ENU heading from the attitude) and scaled so that the first camera's height over the
/// ground plane of the initial map equals the measured height; the origin stays at the first
/// camera. Later keyframes compare their height over the local ground with the measurement;
/// a scale error beyond the dead band is corrected over the keyframes made since the previous
/// correction (the part of the map that drifted), leaving the older map where it is.

#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <limits>
#include <mutex>
#include <optional>

#include "evp/slam/data/map.h"
#include "evp/slam/optimize/gravity_prior.h"
#include "evp/slam/system/slam_options.h"

namespace evp::slam {

/// One telemetry sample (what the TELEMETRY message carries that SLAM uses).
struct Telemetry {
  int64_t utime_us = 0;                                        ///< sample time
  double range_m = std::numeric_limits<double>::quiet_NaN();  ///< downward range along body -z; NaN = none
  double baro_altitude_m = std::numeric_limits<double>::quiet_NaN();  ///< above take-off; NaN = none
  bool attitude_valid = false;
  Eigen::Quaterniond world_from_body = Eigen::Quaterniond::Identity();  ///< ENU from FLU
};

/// A similarity applied to the map: x_new = scale * R * x_old + t.
struct MapSimilarity {
  double scale = 1.0;
  Eigen::Isometry3d new_from_old = Eigen::Isometry3d::Identity();
};

/// A scale-drift correction of the part of the map that drifted: the log of the scale grows
/// linearly in the keyframe id from 0 at `anchor` (the previous correction) to log(scale) at
/// `full_from` (the oldest keyframe of the current keyframe's neighbourhood) and stays there, so
/// the neighbourhood is rescaled as a whole and the map before the anchor not at all. Applied
/// with Map::ScaleAfter(anchor, ScaleOf).
struct ScaleRamp {
  KeyFrameId anchor, full_from;
  double scale = 1.0;
  /// How the current keyframe moved (scale about its old centre, then its shift along the
  /// chain): what poses tracked against it get.
  MapSimilarity at_current;

  /// The factor of keyframe `id`'s offsets: 1 up to the anchor, `scale` from `full_from` on.
  double ScaleOf(KeyFrameId id) const;
};

/// Thread-safe: telemetry from any thread, the rest from whoever holds the map lock.
class WorldAligner {
 public:
  explicit WorldAligner(const WorldOptions& options);

  /// Stores a sample. Returns false (and stores nothing) for NaN/inf attitude, a
  /// non-unit quaternion, an infinite range, or a time older than the newest sample.
  bool Add(const Telemetry& t, std::string* why);
  /// The sample nearest to `utime_us` within max_telemetry_age_s.
  std::optional<Telemetry> At(int64_t utime_us) const;
  /// Height of the body above ground at `utime_us`, m, if measurable.
  std::optional<double> HeightAt(int64_t utime_us) const;
  /// The tilt prior of a camera at `utime_us` (world -z in the camera frame from the attitude
  /// and body_from_camera, sigma from attitude_prior_sigma_deg); nullopt without attitude there,
  /// or when the prior is off (attitude_prior_sigma_deg = 0 or use_telemetry false).
  std::optional<GravityPrior> GravityPriorAt(int64_t utime_us) const;

  /// Angle between the camera rotation cam2_from_cam1 (from vision) and the one the attitude
  /// telemetry gives between `utime1_us` and `utime2_us`, degrees; nullopt without attitude
  /// at both times.
  std::optional<double> RotationErrorDeg(int64_t utime1_us, int64_t utime2_us,
                                         const Eigen::Matrix3d& cam2_from_cam1) const;

  /// Aligns a fresh map whose root keyframe is the first camera at the origin. Caller holds the
  /// map lock. Returns the similarity applied, or nullopt (map untouched) without telemetry or
  /// ground points.
  std::optional<MapSimilarity> Align(Map* map);
  /// Scale-drift correction at keyframe `kf`: compares the height telemetry with the median
  /// height over the keyframe's ground points and, beyond drift_min_error, rescales by
  /// drift_gain of the log error the keyframe's neighbourhood (its covisibles and the keyframes
  /// its points hang on), ramping from the previous correction's keyframe (the root at first)
  /// to it. Returns the correction applied; nullopt if the map was not changed.
  std::optional<ScaleRamp> CorrectDrift(Map* map, KeyFrameId kf);

  /// New options; forgets the alignment (keeps the telemetry samples).
  void Configure(const WorldOptions& options);

  /// The map was replaced by a saved one (Slam::LoadMap): aligned() becomes `metric` (a metric
  /// map is already in the world frame), Align() does nothing, and CorrectDrift() does nothing
  /// either: a loaded map keeps the scale and origin it was saved with, so poses stay in the
  /// saved world frame. Reset() and Configure() end this state. Caller holds the map lock.
  void MarkLoaded(bool metric);

  bool aligned() const { return aligned_; }
  /// True after MarkLoaded until Reset()/Configure().
  bool loaded() const { return loaded_; }
  void Reset();

 private:
  WorldOptions options_;
  Eigen::Matrix3d body_from_camera_;
  mutable std::mutex mutex_;
  std::deque<Telemetry> samples_;
  bool aligned_ = false;
  bool loaded_ = false;
  KeyFrameId drift_anchor_;  ///< keyframe of the last scale correction (the root at first)
};

}  // namespace evp::slam
