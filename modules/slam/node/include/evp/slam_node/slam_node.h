#pragma once
/// The SLAM process: IMAGE and TELEMETRY in, POSE (one per image), SLAM_STATUS (one per
/// image), SLAM_MAP (about 1 Hz) and STATUS out; obeys MISSION_CMD.
///
///   transport::Bus bus(options.transport);
///   SlamNode node(options, &bus);
///   node.Run(InstallShutdownHandlers());   // returns when stop is requested
///
/// Threads: the LCM thread (Bus::SpinUntil) only decodes messages and queues them; the
/// tracking thread owns the Slam system: it pops images from a bounded drop-oldest queue
/// (capacity `image_queue_capacity`: when tracking falls behind, the oldest waiting images are
/// dropped, counted as "images_dropped" and reported, so latency stays bounded), applies queued
/// mission commands between images, tracks, and publishes.
///
/// MISSION_CMD handled here (each acknowledged in STATUS, accepted or refused with a reason):
/// CONFIGURE with has_slam and/or has_camera (SLAM and camera parameters; the map is reset),
/// ENABLE_ESTIMATION / DISABLE_ESTIMATION, RESET_SLAM, SAVE_MAP / LOAD_MAP (map_path; a
/// failure is refused with the reason, counted as map_save_failed / map_load_failed, and the
/// running map is kept). Other types are the drone's business and are ignored.
///
/// Saved maps: `load_map_path` is loaded before the first image (a failure is logged, counted
/// and reported as an event; the node then builds a new map); `save_map_on_exit_path` is
/// written when Run() stops.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "evp/common/bounded_queue.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/image_t.hpp"
#include "evp/mission_cmd_t.hpp"
#include "evp/slam/system/slam.h"
#include "evp/telemetry_t.hpp"
#include "evp/transport/bus.h"
#include "evp/transport/status_reporter.h"

namespace evp::slam_node {

/// Everything evp-slam reads from its YAML file (besides the SLAM settings file).
struct SlamNodeOptions {
  /// SLAM settings: an EVP SLAM YAML file or an ORB-SLAM2/3 settings file; "" = defaults.
  std::string settings = "";
  /// Local mapping: "async" (its own thread, the production setting) or "sync" (inline).
  std::string threading = "async";
  /// Images waiting for the tracker; beyond this the oldest is dropped.
  int image_queue_capacity = 2;
  /// SLAM_MAP publication period, s.
  double map_period_s = 1.0;
  /// Map points sent in SLAM_MAP at most (a uniform sample of the map).
  int map_max_points = 4000;
  /// Position estimation on at start (MISSION_CMD toggles it).
  bool start_enabled = true;
  /// node_status_t period, s.
  double status_period_s = 1.0;
  std::string node_name = "evp-slam";
  /// Where the published reset counter (POSE, SLAM_STATUS, SLAM_MAP) starts: "start_time" =
  /// the process start in whole seconds since 2020-01-01 UTC, so that a restarted evp-slam (a
  /// new map, e.g. respawned by procman) continues above the counter of the one it replaces
  /// and the drone re-aligns its visual frame (true as long as the old process reset fewer
  /// times than the seconds between the two starts); "zero" = count from 0.
  std::string reset_counter_base = "start_time";
  /// Saved map (evp-slam-run --save-map, SAVE_MAP) loaded at start-up; "" = start a new map.
  std::string load_map_path = "";
  /// Where the map is saved when the node stops (SIGINT); "" = not saved.
  std::string save_map_on_exit_path = "";
  transport::TransportOptions transport;

  template <class V>
  void Fields(V& v) {
    v("settings", settings, "path");
    v("threading", threading, "async | sync");
    v("image_queue_capacity", image_queue_capacity, "images");
    v("map_period_s", map_period_s, "s");
    v("map_max_points", map_max_points, "points");
    v("start_enabled", start_enabled, "");
    v("status_period_s", status_period_s, "s");
    v("node_name", node_name, "");
    v("reset_counter_base", reset_counter_base, "start_time | zero");
    v("load_map_path", load_map_path, "path, \"\" = none");
    v("save_map_on_exit_path", save_map_on_exit_path, "path, \"\" = none");
    v("transport", transport, "");
  }
  void Check() const;
};

/// Maps the SLAM and camera parts of a CONFIGURE command onto `options`. Returns the reason if
/// a value is out of range or not finite (options then unchanged).
std::optional<std::string> ApplyConfigure(const evp::mission_cmd_t& cmd, slam::SlamOptions* options);

/// Converts TELEMETRY to the SLAM's telemetry sample.
slam::Telemetry ToSlamTelemetry(const evp::telemetry_t& msg);

/// Builds the POSE message for one tracking result; `reset_counter_base` is added to the
/// SLAM's reset counter.
evp::pose_t MakePose(const slam::TrackResult& r, const evp::image_t& image, int64_t seq,
                     float processing_ms, int32_t reset_counter_base = 0);

/// The reset-counter base of `options.reset_counter_base` for a process started at
/// `wall_time_us` (microseconds since the epoch).
int32_t ResetCounterBase(const SlamNodeOptions& options, int64_t wall_time_us);

/// See the file comment.
class SlamNode {
 public:
  SlamNode(const SlamNodeOptions& options, const slam::SlamOptions& slam_options,
           transport::Bus* bus);
  ~SlamNode();

  /// Spins LCM and tracks until `stop`; then joins its threads. Call once.
  void Run(const StopToken& stop);

  const Counters& counters() { return status_.counters(); }

 private:
  struct QueuedImage {
    std::shared_ptr<const evp::image_t> msg;
    int64_t arrival_us;  // monotonic
  };
  void OnImage(const evp::image_t& msg);
  void OnCommand(const evp::mission_cmd_t& cmd);
  void TrackLoop(const StopToken& stop);
  void HandleCommand(const evp::mission_cmd_t& cmd);
  /// SAVE_MAP / LOAD_MAP: acknowledged, counted, reported; never throws.
  void HandleMapCommand(const evp::mission_cmd_t& cmd);
  /// Saves the map to `path`; false (logged, counted, event) on failure. Any thread.
  bool SaveMap(const std::string& path, std::string* why);
  /// Loads the map at `path`; false (logged, counted, event) on failure. Tracking thread, or
  /// before Run().
  bool LoadMap(const std::string& path, std::string* why);
  void ProcessImage(const QueuedImage& item);
  void PublishMap();

  SlamNodeOptions options_;
  slam::SlamOptions slam_options_;  // tracking thread only
  transport::Bus* bus_;
  transport::StatusReporter status_;
  std::unique_ptr<slam::Slam> slam_;
  BoundedQueue<QueuedImage> images_;
  BoundedQueue<evp::mission_cmd_t> commands_;
  int32_t reset_counter_base_ = 0;  // ResetCounterBase at construction
  int64_t pose_seq_ = 0;
  int64_t status_seq_ = 0;
  int64_t map_seq_ = 0;
  int64_t last_map_us_ = 0;
  int64_t images_received_ = 0;  // LCM thread
  double last_mapping_ms_ = 0;
  // The last SAVE_MAP / LOAD_MAP and its answer (tracking thread), for retransmissions.
  int64_t last_map_command_id_ = 0;
  bool last_map_command_ok_ = false;
  std::string last_map_command_reason_;
};

}  // namespace evp::slam_node
