#include "evp/slam_node/slam_node.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "evp/common/channels.h"
#include "evp/common/log.h"
#include "evp/common/time.h"
#include "evp/pose_t.hpp"
#include "evp/slam_map_t.hpp"
#include "evp/slam_node/image_decode.h"
#include "evp/slam_status_t.hpp"

namespace evp::slam_node {

void SlamNodeOptions::Check() const {
  EVP_CONFIG_CHECK(threading == "async" || threading == "sync", "threading must be async or sync");
  EVP_CONFIG_CHECK(image_queue_capacity >= 1, "image_queue_capacity must be >= 1");
  EVP_CONFIG_CHECK(map_period_s > 0, "map_period_s must be > 0");
  EVP_CONFIG_CHECK(map_max_points >= 0, "map_max_points must be >= 0");
  EVP_CONFIG_CHECK(status_period_s > 0, "status_period_s must be > 0");
  EVP_CONFIG_CHECK(reset_counter_base == "start_time" || reset_counter_base == "zero",
                   "reset_counter_base must be start_time or zero");
  transport.Check();
}

namespace {

bool Finite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

void ToWxyz(const Eigen::Quaterniond& q, double* out) {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}

}  // namespace

std::optional<std::string> ApplyConfigure(const evp::mission_cmd_t& cmd,
                                          slam::SlamOptions* options) {
  slam::SlamOptions next = *options;
  if (cmd.has_slam) {
    const evp::slam_config_t& s = cmd.slam;
    if (!std::isfinite(s.scale_factor)) return std::string("slam.scale_factor is not finite");
    next.orb.num_features = s.num_features;
    next.orb.num_levels = s.pyramid_levels;
    next.orb.scale_factor = s.scale_factor;
    next.orb.fast_threshold_initial = s.fast_threshold_initial;
    next.orb.fast_threshold_min = s.fast_threshold_min;
    next.init.min_matches = s.min_features_init;
    next.tracking.local_map_min_inliers = s.min_features_tracking;
  }
  if (cmd.has_camera) {
    const evp::camera_config_t& c = cmd.camera;
    if (!Finite({c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.k3, c.p1, c.p2, c.fps})) {
      return std::string("camera parameters are not finite");
    }
    next.camera.width = c.width;
    next.camera.height = c.height;
    next.camera.fx = c.fx;
    next.camera.fy = c.fy;
    next.camera.cx = c.cx;
    next.camera.cy = c.cy;
    next.camera.k1 = c.k1;
    next.camera.k2 = c.k2;
    next.camera.k3 = c.k3;
    next.camera.p1 = c.p1;
    next.camera.p2 = c.p2;
    next.camera.fps = c.fps;
    switch (c.colour_space) {
      case evp::image_t::PIXEL_GRAY8: next.camera.colour = "gray"; break;
      case evp::image_t::PIXEL_BGR8: next.camera.colour = "bgr"; break;
      case evp::image_t::PIXEL_RGB8: next.camera.colour = "rgb"; break;
      default: return "unknown colour_space " + std::to_string(c.colour_space);
    }
  }
  try {
    next.Check();
  } catch (const ConfigError& e) {
    return std::string(e.what());
  }
  *options = next;
  return std::nullopt;
}

slam::Telemetry ToSlamTelemetry(const evp::telemetry_t& msg) {
  slam::Telemetry t;
  t.utime_us = msg.header.utime;
  t.range_m = msg.range_valid ? msg.range_m : std::numeric_limits<double>::quiet_NaN();
  t.baro_altitude_m = msg.baro_altitude_m;
  t.attitude_valid = true;  // the transport rejects telemetry without a finite unit attitude
  t.world_from_body = Eigen::Quaterniond(msg.attitude_wxyz[0], msg.attitude_wxyz[1],
                                         msg.attitude_wxyz[2], msg.attitude_wxyz[3]);
  return t;
}

int32_t ResetCounterBase(const SlamNodeOptions& options, int64_t wall_time_us) {
  if (options.reset_counter_base == "zero") return 0;
  constexpr int64_t k2020_s = 1577836800;  // 2020-01-01T00:00:00Z
  // Leaves 2^30 resets of headroom in the int32 counter until 2054.
  const int64_t s = wall_time_us / 1000000 - k2020_s;
  return static_cast<int32_t>(std::clamp<int64_t>(s, 0, int64_t{1} << 30));
}

evp::pose_t MakePose(const slam::TrackResult& r, const evp::image_t& image, int64_t seq,
                     float processing_ms, int32_t reset_counter_base) {
  evp::pose_t p{};
  p.header.seq = seq;
  p.header.utime = image.header.utime;
  p.frame_convention = static_cast<int8_t>(r.frame);
  p.header.frame_id = r.frame == slam::WorldFrame::kWorldMetric ? "world" : "first_camera";
  p.image_seq = image.header.seq;
  p.tracking_state = static_cast<int8_t>(r.state);
  p.reset_counter = reset_counter_base + r.reset_counter;
  p.tracked_features = r.tracked_features;
  p.processing_ms = processing_ms;
  p.position_sigma_m = -1.0f;
  p.orientation_sigma_rad = -1.0f;
  if (r.pose_valid) {
    const Eigen::Vector3d t = r.world_from_camera.translation();
    for (int i = 0; i < 3; ++i) p.position_m[i] = t[i];
    ToWxyz(Eigen::Quaterniond(r.world_from_camera.rotation()).normalized(), p.orientation_wxyz);
  } else {
    p.orientation_wxyz[0] = 1.0;
  }
  return p;
}

SlamNode::SlamNode(const SlamNodeOptions& options, const slam::SlamOptions& slam_options,
                   transport::Bus* bus)
    : options_(options),
      slam_options_(slam_options),
      bus_(bus),
      status_(bus, options.node_name, SecondsToUs(options.status_period_s)),
      slam_(std::make_unique<slam::Slam>(slam_options)),
      images_(static_cast<std::size_t>(options.image_queue_capacity), OverflowPolicy::kDropOldest),
      commands_(64, OverflowPolicy::kDropOldest),
      reset_counter_base_(ResetCounterBase(options, WallTimeUs())) {
  slam_->SetEnabled(options.start_enabled);
  if (!options.load_map_path.empty()) {
    std::string why;
    LoadMap(options.load_map_path, &why);  // a failure is reported; the node starts a new map
  }
  bus_->Subscribe<evp::image_t>(channels::kImage,
                                [this](const evp::image_t& m, const transport::RxInfo&) { OnImage(m); },
                                /*queue_capacity=*/8);
  bus_->Subscribe<evp::telemetry_t>(
      channels::kTelemetry, [this](const evp::telemetry_t& m, const transport::RxInfo&) {
        std::string why;
        if (!slam_->AddTelemetry(ToSlamTelemetry(m), &why)) {
          status_.counters().Add("telemetry_rejected");
        }
      });
  bus_->Subscribe<evp::mission_cmd_t>(
      channels::kMissionCmd,
      [this](const evp::mission_cmd_t& m, const transport::RxInfo&) { OnCommand(m); });
}

SlamNode::~SlamNode() = default;

void SlamNode::OnImage(const evp::image_t& msg) {
  status_.counters().Add("images_received");
  images_.Push(QueuedImage{std::make_shared<const evp::image_t>(msg), MonotonicUs()});
}

void SlamNode::OnCommand(const evp::mission_cmd_t& cmd) {
  switch (cmd.type) {
    case evp::mission_cmd_t::TYPE_CONFIGURE:
      if (!cmd.has_slam && !cmd.has_camera) return;  // mission/link only: not ours
      break;
    case evp::mission_cmd_t::TYPE_ENABLE_ESTIMATION:
    case evp::mission_cmd_t::TYPE_DISABLE_ESTIMATION:
    case evp::mission_cmd_t::TYPE_RESET_SLAM:
    case evp::mission_cmd_t::TYPE_SAVE_MAP:
    case evp::mission_cmd_t::TYPE_LOAD_MAP:
      break;
    default:
      return;  // flight commands
  }
  commands_.Push(cmd);
}

void SlamNode::HandleCommand(const evp::mission_cmd_t& cmd) {
  switch (cmd.type) {
    case evp::mission_cmd_t::TYPE_CONFIGURE: {
      slam::SlamOptions next = slam_options_;
      if (auto why = ApplyConfigure(cmd, &next)) {
        status_.Ack(cmd.command_id, false, *why);
        status_.Event(evp::node_status_t::LEVEL_WARN,
                      "refused CONFIGURE " + std::to_string(cmd.command_id) + ": " + *why);
        return;
      }
      try {
        slam_->Reconfigure(next);
        slam_options_ = next;
        status_.Ack(cmd.command_id, true, "");
        status_.Event(evp::node_status_t::LEVEL_OK, "reconfigured, map reset");
      } catch (const ConfigError& e) {
        status_.Ack(cmd.command_id, false, e.what());
      }
      break;
    }
    case evp::mission_cmd_t::TYPE_ENABLE_ESTIMATION:
      slam_->SetEnabled(true);
      status_.Ack(cmd.command_id, true, "");
      status_.Event(evp::node_status_t::LEVEL_OK, "position estimation enabled");
      break;
    case evp::mission_cmd_t::TYPE_DISABLE_ESTIMATION:
      slam_->SetEnabled(false);
      status_.Ack(cmd.command_id, true, "");
      status_.Event(evp::node_status_t::LEVEL_OK, "position estimation disabled");
      break;
    case evp::mission_cmd_t::TYPE_RESET_SLAM:
      slam_->Reset();
      status_.Ack(cmd.command_id, true, "");
      status_.Event(evp::node_status_t::LEVEL_OK, "map reset by command");
      break;
    case evp::mission_cmd_t::TYPE_SAVE_MAP:
    case evp::mission_cmd_t::TYPE_LOAD_MAP:
      HandleMapCommand(cmd);
      break;
    default:
      break;
  }
  status_.Publish();  // acknowledge at once
}

void SlamNode::HandleMapCommand(const evp::mission_cmd_t& cmd) {
  // evp-mission retransmits with the same command_id until acknowledged: answer again, do not
  // load (or save) a second time.
  if (cmd.command_id > 0 && cmd.command_id == last_map_command_id_) {
    status_.Ack(cmd.command_id, last_map_command_ok_, last_map_command_reason_);
    return;
  }
  const bool save = cmd.type == evp::mission_cmd_t::TYPE_SAVE_MAP;
  std::string why;
  bool ok = false;
  if (cmd.map_path.empty()) {
    why = "map_path is empty";
    status_.counters().Add(save ? "map_save_failed" : "map_load_failed");
  } else {
    ok = save ? SaveMap(cmd.map_path, &why) : LoadMap(cmd.map_path, &why);
  }
  last_map_command_id_ = cmd.command_id;
  last_map_command_ok_ = ok;
  last_map_command_reason_ = ok ? "" : why;
  status_.Ack(cmd.command_id, ok, last_map_command_reason_);
}

bool SlamNode::SaveMap(const std::string& path, std::string* why) {
  try {
    slam_->SaveMap(path, options_.node_name);
  } catch (const std::exception& e) {  // MapFileError, or anything the file system threw
    *why = e.what();
    status_.counters().Add("map_save_failed");
    spdlog::error("cannot save the map: {}", *why);
    status_.Event(evp::node_status_t::LEVEL_WARN, "map not saved: " + *why);
    return false;
  }
  status_.counters().Add("map_saved");
  status_.Event(evp::node_status_t::LEVEL_OK, "map saved to " + path);
  return true;
}

bool SlamNode::LoadMap(const std::string& path, std::string* why) {
  try {
    slam_->LoadMap(path);
  } catch (const std::exception& e) {  // the running map is kept
    *why = e.what();
    status_.counters().Add("map_load_failed");
    spdlog::error("cannot load the map: {}", *why);
    status_.Event(evp::node_status_t::LEVEL_WARN, "map not loaded: " + *why);
    return false;
  }
  status_.counters().Add("map_loaded");
  status_.Event(evp::node_status_t::LEVEL_OK, "map loaded from " + path + ", relocalising");
  return true;
}

void SlamNode::ProcessImage(const QueuedImage& item) {
  const evp::image_t& msg = *item.msg;
  const int64_t start_us = MonotonicUs();
  std::string why;
  const cv::Mat image = DecodeImageMessage(msg, &why);
  if (image.empty()) {
    status_.counters().Add("images_rejected." + why);
    status_.Event(evp::node_status_t::LEVEL_WARN,
                  "image " + std::to_string(msg.header.seq) + " rejected: " + why);
    return;
  }
  const slam::TrackResult r = slam_->TrackImage(image, msg.header.utime);
  if (!r.accepted) {
    status_.counters().Add("images_rejected." + r.reject_reason);
    return;
  }
  const int64_t done_us = MonotonicUs();
  const float processing_ms = static_cast<float>(done_us - item.arrival_us) * 1e-3f;
  bus_->Publish(channels::kPose, MakePose(r, msg, pose_seq_++, processing_ms, reset_counter_base_));

  if (r.timings.mapping_ms > 0) last_mapping_ms_ = r.timings.mapping_ms;
  evp::slam_status_t s{};
  s.header.seq = status_seq_++;
  s.header.utime = msg.header.utime;
  s.header.frame_id = "";
  s.image_seq = msg.header.seq;
  s.tracking_state = static_cast<int8_t>(r.state);
  s.reset_counter = reset_counter_base_ + r.reset_counter;
  s.num_keyframes = r.num_keyframes;
  s.num_map_points = r.num_map_points;
  s.tracked_features = r.tracked_features;
  s.track_ms = static_cast<float>(r.timings.total_ms);
  s.local_mapping_ms = static_cast<float>(last_mapping_ms_);
  s.queue_latency_ms = static_cast<float>(start_us - item.arrival_us) * 1e-3f;
  s.images_received = status_.counters().Get("images_received");
  s.images_dropped = static_cast<int64_t>(images_.dropped());
  s.images_rejected = status_.counters().SumPrefix("images_rejected.");
  bus_->Publish(channels::kSlamStatus, s);
  status_.counters().Add("poses_published");
}

void SlamNode::PublishMap() {
  const auto snap = slam_->Snapshot();
  evp::slam_map_t m{};
  m.header.seq = map_seq_++;
  m.header.utime = snap->utime_us;
  m.header.frame_id = snap->frame == slam::WorldFrame::kWorldMetric ? "world" : "first_camera";
  m.frame_convention = static_cast<int8_t>(snap->frame);
  m.reset_counter = reset_counter_base_ + snap->reset_counter;
  for (const auto& kf : snap->keyframes) {
    evp::keyframe_pose_t k{};
    k.id = kf.id;
    k.utime = kf.utime_us;
    const Eigen::Vector3d t = kf.world_from_camera.translation();
    for (int i = 0; i < 3; ++i) k.position_m[i] = t[i];
    ToWxyz(Eigen::Quaterniond(kf.world_from_camera.rotation()).normalized(), k.orientation_wxyz);
    m.keyframes.push_back(k);
  }
  m.num_keyframes = static_cast<int32_t>(m.keyframes.size());
  m.total_map_points = static_cast<int32_t>(snap->points.size());
  const std::size_t n = snap->points.size();
  const std::size_t max_points = static_cast<std::size_t>(options_.map_max_points);
  const std::size_t step = n <= max_points || max_points == 0 ? 1 : (n + max_points - 1) / max_points;
  for (std::size_t i = 0; i < n && max_points > 0; i += step) {
    m.points_m.push_back({snap->points[i].x(), snap->points[i].y(), snap->points[i].z()});
  }
  m.num_points = static_cast<int32_t>(m.points_m.size());
  bus_->Publish(channels::kSlamMap, m);
}

void SlamNode::TrackLoop(const StopToken& stop) {
  while (!stop.StopRequested()) {
    while (auto cmd = commands_.TryPop()) HandleCommand(*cmd);
    if (auto item = images_.PopFor(std::chrono::milliseconds(50))) {
      try {
        ProcessImage(*item);
      } catch (const std::exception& e) {
        // A bug of ours in one image must not take the base station down: count, report, go on.
        status_.counters().Add("tracking_exceptions");
        status_.Event(evp::node_status_t::LEVEL_ERROR, std::string("tracking failed: ") + e.what());
      }
    }
    const int64_t dropped = static_cast<int64_t>(images_.dropped());
    const int64_t reported = status_.counters().Get("images_dropped");
    if (dropped > reported) {
      status_.counters().Add("images_dropped", dropped - reported);
      status_.Event(evp::node_status_t::LEVEL_WARN,
                    "tracking fell behind: " + std::to_string(dropped) + " images dropped so far");
    }
    // Loop closing and relocalisation figures of the SLAM, mirrored into STATUS.
    auto mirror = [&](const char* status_name, int64_t value) {
      const int64_t shown = status_.counters().Get(status_name);
      if (value != shown) status_.counters().Add(status_name, value - shown);
    };
    const Counters& sc = slam_->counters();
    mirror("loop_closures", sc.Get("loop.closures"));
    mirror("loop_detected", sc.Get("loop.detected"));
    mirror("loop_rejected", sc.Get("loop.rejected"));
    mirror("relocalizations", sc.Get("tracking.relocalizations"));
    mirror("relocalizations_bow", sc.Get("tracking.relocalizations.bow"));
    mirror("scale_corrections", sc.Get("world.scale_corrections"));
    {
      const std::vector<double> loop_ms = slam_->LoopDurationsMs();
      if (!loop_ms.empty()) {
        mirror("loop_ms_last", static_cast<int64_t>(loop_ms.back() + 0.5));
        mirror("loop_ms_max",
               static_cast<int64_t>(*std::max_element(loop_ms.begin(), loop_ms.end()) + 0.5));
      }
    }
    const int64_t now = MonotonicUs();
    if (now - last_map_us_ >= SecondsToUs(options_.map_period_s)) {
      last_map_us_ = now;
      PublishMap();
    }
    status_.MaybePublish();
  }
}

void SlamNode::Run(const StopToken& stop) {
  std::thread tracker([&] { TrackLoop(stop); });
  bus_->SpinUntil(stop);
  images_.Close();
  tracker.join();
  if (!options_.save_map_on_exit_path.empty()) {
    std::string why;
    SaveMap(options_.save_map_on_exit_path, &why);  // a failure is logged and counted
  }
  status_.Publish();
  spdlog::info("stopped: {} images received, {} poses published, {} dropped, {} rejected",
               status_.counters().Get("images_received"),
               status_.counters().Get("poses_published"), status_.counters().Get("images_dropped"),
               status_.counters().SumPrefix("images_rejected."));
}

}  // namespace evp::slam_node
