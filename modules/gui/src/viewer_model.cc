#include "evp/gui/viewer_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "evp/common/channels.h"
#include "evp/mission_cmd_t.hpp"

namespace evp::gui {
namespace {

// Channels whose silence is a lost link.
bool Watched(const std::string& channel) {
  return channel == channels::kImage || channel == channels::kPose ||
         channel == channels::kTelemetry;
}

// Row-major rotation matrix of the unit quaternion (w, x, y, z).
std::array<double, 9> RotationFromQuaternion(const double (&q)[4]) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (n > 0) {
    w /= n;
    x /= n;
    y /= n;
    z /= n;
  }
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

CameraPose MakeCameraPose(int64_t utime, const double (&p)[3], const double (&q)[4]) {
  CameraPose c;
  c.utime = utime;
  c.position_m = {p[0], p[1], p[2]};
  c.world_from_camera_r = RotationFromQuaternion(q);
  return c;
}

bool ValidState(int state) {
  return state == evp::pose_t::STATE_OK || state == evp::pose_t::STATE_RELOCALIZED;
}

template <class T>
void Bound(std::deque<T>* d, int max_size) {
  while (static_cast<int>(d->size()) > std::max(1, max_size)) d->pop_front();
}

std::string Format(const char* fmt, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, value);
  return buf;
}

}  // namespace

void ViewerModelOptions::Check() const {
  EVP_CONFIG_CHECK(max_trajectory_points > 0, "max_trajectory_points must be > 0");
  EVP_CONFIG_CHECK(max_error_samples > 0, "max_error_samples must be > 0");
  EVP_CONFIG_CHECK(max_truth_history > 0, "max_truth_history must be > 0");
  EVP_CONFIG_CHECK(max_pending_poses > 0, "max_pending_poses must be > 0");
  EVP_CONFIG_CHECK(max_link_events > 0, "max_link_events must be > 0");
  EVP_CONFIG_CHECK(link_gap_s > 0, "link_gap_s must be > 0");
  EVP_CONFIG_CHECK(truth_match_max_dt_s > 0, "truth_match_max_dt_s must be > 0");
  EVP_CONFIG_CHECK(rate_window_s > 0, "rate_window_s must be > 0");
}

ViewerModel::ViewerModel(const ViewerModelOptions& options) : options_(options) {
  options_.Check();
}

void ViewerModel::NoteMessageLocked(const std::string& channel, int64_t recv_utime) {
  CheckGapsLocked(recv_utime);
  ChannelState& c = channels_[channel];
  if (c.count == 0) {
    c.first_recv_utime = recv_utime;
    AddEventLocked(recv_utime, LinkEvent::Kind::kFirstMessage, channel,
                   "first message on " + channel);
  } else if (c.lost) {
    AddEventLocked(
        recv_utime, LinkEvent::Kind::kLinkBack, channel,
        "link back: " + channel + " after " +
            Format("%.1f s", 1e-6 * static_cast<double>(recv_utime - c.last_recv_utime)));
  }
  c.lost = false;
  ++c.count;
  c.last_recv_utime = recv_utime;
  c.recent_recv.push_back(recv_utime);
  const int64_t window_us = static_cast<int64_t>(options_.rate_window_s * 1e6);
  while (!c.recent_recv.empty() && c.recent_recv.front() < recv_utime - window_us) {
    c.recent_recv.pop_front();
  }
}

void ViewerModel::CheckGapsLocked(int64_t now_utime) {
  const int64_t gap_us = static_cast<int64_t>(options_.link_gap_s * 1e6);
  for (auto& [name, c] : channels_) {
    if (!Watched(name) || c.lost || c.count == 0) continue;
    if (now_utime - c.last_recv_utime > gap_us) {
      c.lost = true;
      // Dated when the silence crossed the threshold, even if noticed later.
      AddEventLocked(c.last_recv_utime + gap_us, LinkEvent::Kind::kLinkLost, name,
                     "link lost: no " + name + " for " + Format("%.1f s", options_.link_gap_s));
    }
  }
}

void ViewerModel::AddEventLocked(int64_t recv_utime, LinkEvent::Kind kind,
                                 const std::string& channel, std::string text) {
  LinkEvent e;
  e.recv_utime = recv_utime;
  e.kind = kind;
  e.channel = channel;
  e.text = std::move(text);
  events_.push_back(std::move(e));
  Bound(&events_, options_.max_link_events);
}

void ViewerModel::NoteTimeOriginLocked(int64_t utime) {
  if (t0_utime_ == 0 || utime < t0_utime_) t0_utime_ = utime;
}

void ViewerModel::OnPose(const evp::pose_t& msg, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  NoteMessageLocked(channels::kPose, recv_utime);
  tracked_features_ = msg.tracked_features;
  processing_ms_ = msg.processing_ms;
  if (msg.tracking_state != last_tracking_state_) {
    if (last_tracking_state_ >= 0 || msg.tracking_state != evp::pose_t::STATE_INITIALIZING) {
      AddEventLocked(recv_utime, LinkEvent::Kind::kTrackingChange, channels::kPose,
                     std::string("tracking ") +
                         (last_tracking_state_ < 0 ? "" : TrackingStateName(last_tracking_state_)) +
                         (last_tracking_state_ < 0 ? "" : " -> ") +
                         TrackingStateName(msg.tracking_state));
    }
    last_tracking_state_ = msg.tracking_state;
  }
  if (last_reset_counter_ >= 0 && msg.reset_counter > last_reset_counter_) {
    AddEventLocked(recv_utime, LinkEvent::Kind::kReset, channels::kPose,
                   "reset counter " + std::to_string(last_reset_counter_) + " -> " +
                       std::to_string(msg.reset_counter));
  }
  last_reset_counter_ = msg.reset_counter;
  if (!ValidState(msg.tracking_state)) return;

  NoteTimeOriginLocked(msg.header.utime);
  has_pose_ = true;
  pose_metric_ = msg.frame_convention == evp::pose_t::FRAME_WORLD_METRIC;
  current_camera_ = MakeCameraPose(msg.header.utime, msg.position_m, msg.orientation_wxyz);
  TimedPoint p{msg.header.utime, current_camera_.position_m};
  estimate_.push_back(p);
  Bound(&estimate_, options_.max_trajectory_points);
  pending_.push_back(p);
  Bound(&pending_, options_.max_pending_poses);
  PairPendingLocked();
}

void ViewerModel::OnGroundTruth(const evp::body_state_t& msg, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  NoteMessageLocked(channels::kGroundTruth, recv_utime);
  NoteTimeOriginLocked(msg.header.utime);
  has_truth_camera_ = true;
  truth_camera_ =
      MakeCameraPose(msg.header.utime, msg.camera_position_m, msg.camera_orientation_wxyz);
  TimedPoint p{msg.header.utime, truth_camera_.position_m};
  truth_.push_back(p);
  Bound(&truth_, options_.max_trajectory_points);
  // Keep the pairing history sorted by time (the bus already rejects large backward jumps).
  auto it = std::upper_bound(truth_recent_.begin(), truth_recent_.end(), p.utime,
                             [](int64_t t, const TimedPoint& q) { return t < q.utime; });
  truth_recent_.insert(it, p);
  Bound(&truth_recent_, options_.max_truth_history);
  PairPendingLocked();
}

bool ViewerModel::PairLocked(const TimedPoint& estimate, ErrorSample* out) const {
  if (truth_recent_.empty()) return false;
  auto it = std::lower_bound(truth_recent_.begin(), truth_recent_.end(), estimate.utime,
                             [](const TimedPoint& q, int64_t t) { return q.utime < t; });
  const TimedPoint* best = nullptr;
  if (it != truth_recent_.end()) best = &*it;
  if (it != truth_recent_.begin()) {
    const TimedPoint& prev = *std::prev(it);
    if (best == nullptr ||
        std::llabs(prev.utime - estimate.utime) <= std::llabs(best->utime - estimate.utime)) {
      best = &prev;
    }
  }
  const double dt_s = 1e-6 * static_cast<double>(best->utime - estimate.utime);
  if (std::abs(dt_s) > options_.truth_match_max_dt_s) return false;
  out->utime = estimate.utime;
  out->dt_s = dt_s;
  double sq = 0.0;
  for (int i = 0; i < 3; ++i) {
    out->delta_m[i] = estimate.position_m[i] - best->position_m[i];
    sq += out->delta_m[i] * out->delta_m[i];
  }
  out->error_m = std::sqrt(sq);
  return true;
}

void ViewerModel::PairPendingLocked() {
  if (truth_recent_.empty()) return;
  const int64_t newest_truth = truth_recent_.back().utime;
  const int64_t max_dt_us = static_cast<int64_t>(options_.truth_match_max_dt_s * 1e6);
  // A pose is paired once a truth at or after its time has arrived (the nearest one is then
  // known), or once no later truth can come close enough. Poses are kept in arrival order.
  while (!pending_.empty()) {
    const TimedPoint& p = pending_.front();
    if (newest_truth < p.utime && newest_truth >= p.utime - max_dt_us) break;  // wait
    ErrorSample e;
    if (newest_truth >= p.utime && PairLocked(p, &e)) {
      errors_.push_back(e);
      Bound(&errors_, options_.max_error_samples);
    }
    pending_.pop_front();
  }
}

void ViewerModel::OnSlamMap(const evp::slam_map_t& msg, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  NoteMessageLocked(channels::kSlamMap, recv_utime);
  keyframes_.clear();
  keyframes_.reserve(msg.keyframes.size());
  for (const auto& kf : msg.keyframes) {
    keyframes_.push_back(MakeCameraPose(kf.utime, kf.position_m, kf.orientation_wxyz));
  }
  map_points_.clear();
  map_points_.reserve(msg.points_m.size());
  for (const auto& p : msg.points_m) {
    if (p.size() == 3) map_points_.push_back({p[0], p[1], p[2]});
  }
  map_total_points_ = msg.total_map_points;
  map_metric_ = msg.frame_convention == evp::pose_t::FRAME_WORLD_METRIC;
}

void ViewerModel::OnSlamStatus(const evp::slam_status_t& msg, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  NoteMessageLocked(channels::kSlamStatus, recv_utime);
  has_slam_status_ = true;
  slam_status_ = msg;
}

void ViewerModel::OnImage(const evp::image_t& /*msg*/, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  NoteMessageLocked(channels::kImage, recv_utime);
}

std::string ViewerModel::CommandLabelLocked(int64_t command_id) const {
  auto it = commands_sent_.find(command_id);
  std::string label = "#" + std::to_string(command_id);
  if (it != commands_sent_.end()) label += std::string(" ") + CommandTypeName(it->second);
  return label;
}

void ViewerModel::NoteAcksLocked(const std::string& source, const std::vector<evp::cmd_ack_t>& acks,
                                 int64_t recv_utime) {
  for (const auto& ack : acks) {
    if (!acks_seen_.insert({source, ack.command_id}).second) continue;  // repeated in each msg
    if (ack.accepted) {
      AddEventLocked(recv_utime, LinkEvent::Kind::kAckAccepted, "",
                     "ack " + CommandLabelLocked(ack.command_id) + " accepted by " + source);
    } else {
      AddEventLocked(recv_utime, LinkEvent::Kind::kAckRefused, "",
                     "ack " + CommandLabelLocked(ack.command_id) + " REFUSED by " + source + ": " +
                         (ack.reason.empty() ? "(no reason)" : ack.reason));
    }
  }
}

void ViewerModel::OnTelemetry(const evp::telemetry_t& msg, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  NoteMessageLocked(channels::kTelemetry, recv_utime);
  NoteAcksLocked("drone", msg.acks, recv_utime);
  has_telemetry_ = true;
  telemetry_ = msg;
  telemetry_.acks.clear();
  telemetry_.num_acks = 0;
}

void ViewerModel::OnNodeStatus(const evp::node_status_t& msg, int64_t recv_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  NoteMessageLocked(channels::kStatus, recv_utime);
  const std::string node = msg.node.empty() ? "?" : msg.node;
  for (const auto& c : msg.counters) {
    if (c.name.find(".rejected.") == std::string::npos &&
        c.name.find("handler_error") == std::string::npos) {
      continue;
    }
    int64_t& last = reject_counters_[{node, c.name}];  // 0 when first seen
    if (c.value > last) {
      AddEventLocked(recv_utime, LinkEvent::Kind::kRejects, "",
                     node + ": " + c.name + " +" + std::to_string(c.value - last) + " (total " +
                         std::to_string(c.value) + ")");
    }
    last = c.value;
  }
  NoteAcksLocked(node, msg.acks, recv_utime);
  std::string& last_message = node_messages_[node];
  if (msg.level >= evp::node_status_t::LEVEL_WARN && !msg.message.empty() &&
      msg.message != last_message) {
    AddEventLocked(recv_utime, LinkEvent::Kind::kNodeMessage, "",
                   node + (msg.level >= evp::node_status_t::LEVEL_ERROR ? " ERROR: " : " warn: ") +
                       msg.message);
  }
  last_message = msg.message;
}

void ViewerModel::OnCommandSent(int64_t command_id, int type, int64_t utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  commands_sent_[command_id] = type;
  last_command_id_ = std::max(last_command_id_, command_id);
  AddEventLocked(utime, LinkEvent::Kind::kCommandSent, channels::kMissionCmd,
                 "sent " + CommandLabelLocked(command_id));
}

void ViewerModel::Tick(int64_t now_utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  CheckGapsLocked(now_utime);
}

std::shared_ptr<const ViewerSnapshot> ViewerModel::Snapshot(int64_t now_utime) const {
  auto s = std::make_shared<ViewerSnapshot>();
  std::lock_guard<std::mutex> lock(mutex_);
  s->now_utime = now_utime;
  s->t0_utime = t0_utime_;
  s->has_pose = has_pose_;
  s->pose_metric = pose_metric_;
  s->estimate.assign(estimate_.begin(), estimate_.end());
  s->truth.assign(truth_.begin(), truth_.end());
  s->errors.assign(errors_.begin(), errors_.end());
  s->current_camera = current_camera_;
  s->has_truth_camera = has_truth_camera_;
  s->truth_camera = truth_camera_;
  s->keyframes = keyframes_;
  s->map_points = map_points_;
  s->map_total_points = map_total_points_;
  s->map_metric = map_metric_;
  s->tracking_state = last_tracking_state_;
  s->reset_counter = std::max(0, last_reset_counter_);
  s->tracked_features = tracked_features_;
  s->processing_ms = processing_ms_;
  if (has_slam_status_) {
    s->num_keyframes = slam_status_.num_keyframes;
    s->num_map_points = slam_status_.num_map_points;
    s->track_ms = slam_status_.track_ms;
    s->images_dropped = slam_status_.images_dropped;
    if (last_tracking_state_ < 0) s->tracking_state = slam_status_.tracking_state;
  }
  if (has_telemetry_) {
    s->has_telemetry = true;
    s->mission_state = telemetry_.mission_state;
    s->position_source = telemetry_.position_source;
    s->estimation_enabled = telemetry_.estimation_enabled;
    s->gps_fix = telemetry_.gps_fix;
    s->battery_v = telemetry_.battery_v;
    s->pose_age_s = telemetry_.pose_age_s;
  }
  const int64_t window_us = static_cast<int64_t>(options_.rate_window_s * 1e6);
  const int64_t gap_us = static_cast<int64_t>(options_.link_gap_s * 1e6);
  for (const auto& [name, c] : channels_) {
    ChannelStats st;
    st.count = c.count;
    st.age_s = 1e-6 * static_cast<double>(now_utime - c.last_recv_utime);
    st.lost = c.lost || (Watched(name) && now_utime - c.last_recv_utime > gap_us);
    const auto n = std::count_if(c.recent_recv.begin(), c.recent_recv.end(), [&](int64_t t) {
      return t > now_utime - window_us && t <= now_utime;
    });
    if (now_utime - c.first_recv_utime >= window_us) {
      st.rate_hz = static_cast<double>(n) / options_.rate_window_s;
    } else if (n >= 2 && c.last_recv_utime > c.first_recv_utime) {
      // Younger than the window: over the span of what arrived.
      st.rate_hz = static_cast<double>(n - 1) /
                   (1e-6 * static_cast<double>(c.last_recv_utime - c.first_recv_utime));
    }
    if (st.rate_hz < 0) st.rate_hz = 0;
    s->channels[name] = st;
  }
  s->events.assign(events_.begin(), events_.end());
  s->last_command_id = last_command_id_;
  return s;
}

const char* TrackingStateName(int state) {
  switch (state) {
    case evp::pose_t::STATE_INITIALIZING:
      return "INITIALIZING";
    case evp::pose_t::STATE_OK:
      return "OK";
    case evp::pose_t::STATE_LOST:
      return "LOST";
    case evp::pose_t::STATE_RELOCALIZED:
      return "RELOCALIZED";
    case evp::pose_t::STATE_DISABLED:
      return "DISABLED";
    default:
      return "-";
  }
}

const char* MissionStateName(int state) {
  switch (state) {
    case evp::telemetry_t::MISSION_IDLE:
      return "IDLE";
    case evp::telemetry_t::MISSION_CONFIGURED:
      return "CONFIGURED";
    case evp::telemetry_t::MISSION_TAKING_OFF:
      return "TAKING_OFF";
    case evp::telemetry_t::MISSION_FLYING:
      return "FLYING";
    case evp::telemetry_t::MISSION_PAUSED:
      return "PAUSED";
    case evp::telemetry_t::MISSION_RETURNING:
      return "RETURNING";
    case evp::telemetry_t::MISSION_LANDING:
      return "LANDING";
    case evp::telemetry_t::MISSION_LANDED:
      return "LANDED";
    case evp::telemetry_t::MISSION_FAILSAFE:
      return "FAILSAFE";
    default:
      return "-";
  }
}

const char* PositionSourceName(int source) {
  switch (source) {
    case evp::telemetry_t::SOURCE_GPS:
      return "GPS";
    case evp::telemetry_t::SOURCE_VISION:
      return "VISION";
    case evp::telemetry_t::SOURCE_NONE:
      return "NONE";
    default:
      return "-";
  }
}

const char* CommandTypeName(int type) {
  switch (type) {
    case evp::mission_cmd_t::TYPE_CONFIGURE:
      return "CONFIGURE";
    case evp::mission_cmd_t::TYPE_START:
      return "START";
    case evp::mission_cmd_t::TYPE_STOP:
      return "STOP";
    case evp::mission_cmd_t::TYPE_RESUME:
      return "RESUME";
    case evp::mission_cmd_t::TYPE_ENABLE_ESTIMATION:
      return "ENABLE_ESTIMATION";
    case evp::mission_cmd_t::TYPE_DISABLE_ESTIMATION:
      return "DISABLE_ESTIMATION";
    case evp::mission_cmd_t::TYPE_RESET_SLAM:
      return "RESET_SLAM";
    case evp::mission_cmd_t::TYPE_RETURN:
      return "RETURN";
    case evp::mission_cmd_t::TYPE_LAND:
      return "LAND";
    case evp::mission_cmd_t::TYPE_SAVE_MAP:
      return "SAVE_MAP";
    case evp::mission_cmd_t::TYPE_LOAD_MAP:
      return "LOAD_MAP";
    default:
      return "?";
  }
}

}  // namespace evp::gui
