#include "evp/slam/system/world_alignment.h"

#include <algorithm>
#include <cmath>

#include "evp/common/stats.h"

namespace evp::slam {
namespace {
constexpr std::size_t kMaxSamples = 20000;

}  // namespace

WorldAligner::WorldAligner(const WorldOptions& options) { Configure(options); }

void WorldAligner::Configure(const WorldOptions& options) {
  std::lock_guard<std::mutex> lock(mutex_);
  options_ = options;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) body_from_camera_(r, c) = options.body_from_camera[3 * r + c];
  }
  aligned_ = false;
  loaded_ = false;
  drift_anchor_ = KeyFrameId();
}

bool WorldAligner::Add(const Telemetry& t, std::string* why) {
  auto reject = [&](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  if (t.attitude_valid) {
    const auto& q = t.world_from_body;
    if (!std::isfinite(q.w()) || !std::isfinite(q.x()) || !std::isfinite(q.y()) ||
        !std::isfinite(q.z())) {
      return reject("attitude not finite");
    }
    if (std::abs(q.norm() - 1.0) > 1e-3) return reject("attitude not a unit quaternion");
  }
  if (std::isinf(t.range_m) || std::isinf(t.baro_altitude_m)) return reject("height infinite");
  std::lock_guard<std::mutex> lock(mutex_);
  if (!samples_.empty() && t.utime_us <= samples_.back().utime_us) {
    return reject("telemetry time not increasing");
  }
  samples_.push_back(t);
  if (samples_.size() > kMaxSamples) samples_.pop_front();
  return true;
}

std::optional<Telemetry> WorldAligner::At(int64_t utime_us) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (samples_.empty()) return std::nullopt;
  auto it = std::lower_bound(samples_.begin(), samples_.end(), utime_us,
                             [](const Telemetry& s, int64_t u) { return s.utime_us < u; });
  const Telemetry* best = nullptr;
  int64_t best_dt = INT64_MAX;
  for (auto c : {it, it == samples_.begin() ? it : it - 1}) {
    if (c == samples_.end()) continue;
    const int64_t dt = std::llabs(c->utime_us - utime_us);
    if (dt < best_dt) {
      best_dt = dt;
      best = &*c;
    }
  }
  if (!best || best_dt > options_.max_telemetry_age_s * 1e6) return std::nullopt;
  return *best;
}

std::optional<GravityPrior> WorldAligner::GravityPriorAt(int64_t utime_us) const {
  if (!options_.use_telemetry || options_.attitude_prior_sigma_deg <= 0) return std::nullopt;
  const auto t = At(utime_us);
  if (!t || !t->attitude_valid) return std::nullopt;
  const Eigen::Vector3d down_in_body =
      t->world_from_body.normalized().conjugate() * Eigen::Vector3d(0, 0, -1);
  GravityPrior prior;
  prior.down_in_cam = (body_from_camera_.transpose() * down_in_body).normalized();
  prior.sigma_rad = options_.attitude_prior_sigma_deg * M_PI / 180.0;
  return prior;
}

std::optional<double> WorldAligner::HeightAt(int64_t utime_us) const {
  const auto t = At(utime_us);
  if (!t) return std::nullopt;
  double h = std::numeric_limits<double>::quiet_NaN();
  if (std::isfinite(t->range_m) && t->range_m > 0 && t->range_m <= options_.max_range_m) {
    // Range along body -z; vertical component with the attitude.
    const double cos_tilt = t->attitude_valid ? t->world_from_body.toRotationMatrix()(2, 2) : 1.0;
    h = t->range_m * cos_tilt;
  } else if (options_.use_baro && std::isfinite(t->baro_altitude_m)) {
    h = t->baro_altitude_m;
  }
  if (!std::isfinite(h) || h < options_.min_height_m) return std::nullopt;
  return h;
}

std::optional<double> WorldAligner::RotationErrorDeg(int64_t utime1_us, int64_t utime2_us,
                                                     const Eigen::Matrix3d& cam2_from_cam1) const {
  const auto t1 = At(utime1_us);
  const auto t2 = At(utime2_us);
  if (!t1 || !t2 || !t1->attitude_valid || !t2->attitude_valid) return std::nullopt;
  const Eigen::Matrix3d world_from_cam1 = t1->world_from_body.toRotationMatrix() * body_from_camera_;
  const Eigen::Matrix3d world_from_cam2 = t2->world_from_body.toRotationMatrix() * body_from_camera_;
  const Eigen::Matrix3d telemetry = world_from_cam2.transpose() * world_from_cam1;
  const Eigen::AngleAxisd error(telemetry.transpose() * cam2_from_cam1);
  return std::abs(error.angle()) * 180.0 / M_PI;
}

std::optional<MapSimilarity> WorldAligner::Align(Map* map) {
  if (!options_.use_telemetry || aligned_ || loaded_) return std::nullopt;
  const KeyFrame* root = map->keyframe(map->root());
  if (!root) return std::nullopt;
  const auto t = At(root->utime_us);
  const auto h = HeightAt(root->utime_us);
  if (!t || !t->attitude_valid || !h) return std::nullopt;
  // world_from_cam of the root camera, which is the map origin.
  const Eigen::Matrix3d world_from_map =
      t->world_from_body.toRotationMatrix() * body_from_camera_ * root->cam_from_world.linear();
  const Eigen::Vector3d c = root->CenterInWorld();
  // Ground plane of the initial map: the points below the camera, height by the median.
  std::vector<double> below;
  for (const auto& [id, mp] : map->points()) {
    const double dz = (world_from_map * (mp->position_in_world - c)).z();
    if (dz < 0) below.push_back(-dz);
  }
  if (below.size() < 10) return std::nullopt;
  const double height_map = Median(below);
  if (height_map <= 0) return std::nullopt;
  MapSimilarity sim;
  sim.scale = *h / height_map;
  sim.new_from_old.linear() = world_from_map;
  sim.new_from_old.translation() = -sim.scale * (world_from_map * c);
  map->Transform(sim.scale, sim.new_from_old);
  aligned_ = true;
  drift_anchor_ = map->root();
  return sim;
}

double ScaleRamp::ScaleOf(KeyFrameId id) const {
  if (id <= anchor) return 1.0;
  if (id >= full_from) return scale;
  const double f = static_cast<double>(id.value - anchor.value) /
                   static_cast<double>(full_from.value - anchor.value);
  return std::exp(f * std::log(scale));
}

std::optional<ScaleRamp> WorldAligner::CorrectDrift(Map* map, KeyFrameId kf_id) {
  if (!aligned_ || loaded_ || !options_.correct_scale_drift) return std::nullopt;
  const KeyFrame* kf = map->keyframe(kf_id);
  if (!kf || !drift_anchor_.valid() || kf_id <= drift_anchor_) return std::nullopt;
  const auto h = HeightAt(kf->utime_us);
  if (!h) return std::nullopt;
  const Eigen::Vector3d c = kf->CenterInWorld();
  std::vector<double> below;
  // The neighbourhood starts at the oldest keyframe the keyframe's points move with
  // (Map::AnchorKeyFrame) or it is covisible with.
  KeyFrameId oldest = kf_id;
  for (MapPointId id : kf->points) {
    const MapPoint* mp = map->point(id);
    if (!mp) continue;
    if (mp->position_in_world.z() < c.z()) below.push_back(c.z() - mp->position_in_world.z());
    const KeyFrameId anchor = map->AnchorKeyFrame(*mp);
    if (anchor.valid()) oldest = std::min(oldest, anchor);
  }
  if (!kf->covisibility.empty()) oldest = std::min(oldest, kf->covisibility.begin()->first);
  if (static_cast<int>(below.size()) < options_.drift_min_points) return std::nullopt;
  const double estimated = Median(below);
  if (estimated <= 0) return std::nullopt;
  const double ratio = *h / estimated;
  if (std::abs(ratio - 1.0) < options_.drift_min_error) return std::nullopt;
  ScaleRamp ramp;
  ramp.full_from = oldest;
  // A neighbourhood reaching back past the previous correction is rescaled as a whole, from
  // its oldest keyframe on (the whole map about the root when it reaches the root).
  ramp.anchor = std::min(drift_anchor_, KeyFrameId(oldest.value - 1));
  ramp.scale = std::exp(options_.drift_gain * std::log(ratio));
  map->ScaleAfter(ramp.anchor, [&](KeyFrameId id) { return ramp.ScaleOf(id); });
  // x' = c' + s (x - c) for what was tracked against the current keyframe.
  const Eigen::Vector3d c_new = map->keyframe(kf_id)->CenterInWorld();
  ramp.at_current.scale = ramp.scale;
  ramp.at_current.new_from_old.translation() = c_new - ramp.scale * c;
  drift_anchor_ = kf_id;
  return ramp;
}

void WorldAligner::MarkLoaded(bool metric) {
  aligned_ = metric;
  loaded_ = true;
}

void WorldAligner::Reset() {
  aligned_ = false;
  loaded_ = false;
  drift_anchor_ = KeyFrameId();
}

}  // namespace evp::slam
