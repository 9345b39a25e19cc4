#pragma once
/// The viewer's state, without any window: ingests the base station's messages and keeps
/// bounded histories (trajectories, errors, time series, the link-event log, channel rates);
/// Snapshot() returns an immutable copy for drawing.
///
///   ViewerModel model(options);
///   model.OnPose(pose, rx.recv_utime);          // LCM thread
///   model.Tick(WallTimeUs());                   // any thread: detects silent links
///   auto snap = model.Snapshot(WallTimeUs());   // render thread
///
/// Times: message header utimes (measurement times) order the histories and pair estimates with
/// ground truth; `recv_utime` (wall time of reception) drives rates, gaps and event times.
/// Thread-safe: every method may be called from any thread (one internal mutex, held briefly).

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "evp/body_state_t.hpp"
#include "evp/common/options.h"
#include "evp/gui/viewer_snapshot.h"
#include "evp/image_t.hpp"
#include "evp/node_status_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/slam_map_t.hpp"
#include "evp/slam_status_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::gui {

/// Bounds and thresholds of the model.
struct ViewerModelOptions {
  int max_trajectory_points = 20000;  ///< per trajectory (estimate, truth), points
  int max_error_samples = 20000;      ///< error history, samples
  int max_truth_history = 4000;       ///< ground truth kept for pairing, messages
  int max_pending_poses = 200;        ///< poses waiting for a later truth to pair with
  int max_link_events = 200;          ///< link-event log, events
  double link_gap_s = 0.5;            ///< silence on IMAGE/POSE/TELEMETRY that means "link lost", s
  double truth_match_max_dt_s = 0.05;  ///< largest |t_truth - t_pose| paired as an error sample, s
  double rate_window_s = 2.0;          ///< window of the per-channel rates, s

  template <class V>
  void Fields(V& v) {
    v("max_trajectory_points", max_trajectory_points, "points");
    v("max_error_samples", max_error_samples, "samples");
    v("max_truth_history", max_truth_history, "messages");
    v("max_pending_poses", max_pending_poses, "poses");
    v("max_link_events", max_link_events, "events");
    v("link_gap_s", link_gap_s, "s");
    v("truth_match_max_dt_s", truth_match_max_dt_s, "s");
    v("rate_window_s", rate_window_s, "s");
  }
  void Check() const;
};

/// See the file comment.
class ViewerModel {
 public:
  explicit ViewerModel(const ViewerModelOptions& options = {});

  void OnPose(const evp::pose_t& msg, int64_t recv_utime);
  void OnGroundTruth(const evp::body_state_t& msg, int64_t recv_utime);
  void OnSlamMap(const evp::slam_map_t& msg, int64_t recv_utime);
  void OnSlamStatus(const evp::slam_status_t& msg, int64_t recv_utime);
  void OnTelemetry(const evp::telemetry_t& msg, int64_t recv_utime);
  void OnNodeStatus(const evp::node_status_t& msg, int64_t recv_utime);
  /// IMAGE is watched for rate and gaps only (the pixels are not kept).
  void OnImage(const evp::image_t& msg, int64_t recv_utime);

  /// Records that this viewer sent MISSION_CMD `command_id` of `type` (mission_cmd_t::TYPE_*),
  /// so that acknowledgements can name it.
  void OnCommandSent(int64_t command_id, int type, int64_t utime);

  /// Declares "link lost" for every watched channel silent for longer than link_gap_s at
  /// `now_utime` (wall time). Call it regularly (the render loop does).
  void Tick(int64_t now_utime);

  /// An immutable copy of everything drawn, at wall time `now_utime` (rates and ages use it).
  std::shared_ptr<const ViewerSnapshot> Snapshot(int64_t now_utime) const;

  const ViewerModelOptions& options() const { return options_; }

 private:
  struct ChannelState {
    int64_t count = 0;
    int64_t first_recv_utime = 0;
    int64_t last_recv_utime = 0;
    bool lost = false;
    std::deque<int64_t> recent_recv;  // receive times within the rate window
  };

  // All *Locked methods expect mutex_ held.
  void NoteMessageLocked(const std::string& channel, int64_t recv_utime);
  void CheckGapsLocked(int64_t now_utime);
  void AddEventLocked(int64_t recv_utime, LinkEvent::Kind kind, const std::string& channel,
                      std::string text);
  void PairPendingLocked();
  bool PairLocked(const TimedPoint& estimate, ErrorSample* out) const;
  void NoteAcksLocked(const std::string& source, const std::vector<evp::cmd_ack_t>& acks,
                      int64_t recv_utime);
  void NoteTimeOriginLocked(int64_t utime);
  std::string CommandLabelLocked(int64_t command_id) const;

  const ViewerModelOptions options_;
  mutable std::mutex mutex_;

  std::map<std::string, ChannelState> channels_;
  std::deque<TimedPoint> estimate_;
  std::deque<TimedPoint> truth_;         // trajectory for drawing (bounded by points)
  std::deque<TimedPoint> truth_recent_;  // for pairing, sorted by utime
  std::deque<TimedPoint> pending_;       // estimates newer than the newest truth
  std::deque<ErrorSample> errors_;
  std::deque<LinkEvent> events_;

  int64_t t0_utime_ = 0;
  bool has_pose_ = false;
  bool pose_metric_ = true;
  CameraPose current_camera_;
  bool has_truth_camera_ = false;
  CameraPose truth_camera_;
  int last_tracking_state_ = -1;
  int32_t last_reset_counter_ = -1;
  int32_t tracked_features_ = 0;
  float processing_ms_ = 0.0f;

  std::vector<CameraPose> keyframes_;
  std::vector<std::array<float, 3>> map_points_;
  int32_t map_total_points_ = 0;
  bool map_metric_ = true;

  bool has_slam_status_ = false;
  evp::slam_status_t slam_status_;
  bool has_telemetry_ = false;
  evp::telemetry_t telemetry_;  // latest, acks cleared

  std::map<std::pair<std::string, std::string>, int64_t> reject_counters_;  // (node, name)
  std::map<std::string, std::string> node_messages_;                        // node -> message
  std::set<std::pair<std::string, int64_t>> acks_seen_;                     // (source, id)
  std::map<int64_t, int> commands_sent_;                                    // id -> type
  int64_t last_command_id_ = 0;
};

}  // namespace evp::gui
