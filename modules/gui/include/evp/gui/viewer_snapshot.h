#pragma once
/// What the viewer draws at one instant: an immutable value built by ViewerModel::Snapshot().
/// No MRPT, no LCM objects: plain values a render thread may read without locks.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace evp::gui {

/// One timed position, world frame (metres, or up to scale when the pose is not metric).
struct TimedPoint {
  int64_t utime = 0;                   ///< measurement time, microseconds since the epoch
  std::array<double, 3> position_m{};  ///< camera centre in the world frame
};

/// One estimate-vs-truth comparison: the pose at `utime` against the ground truth nearest in
/// time (|dt_s| within ViewerModelOptions::truth_match_max_dt_s).
struct ErrorSample {
  int64_t utime = 0;                ///< pose time, microseconds
  double error_m = 0.0;             ///< |estimate - truth| of the camera centre, metres
  std::array<double, 3> delta_m{};  ///< estimate - truth, world frame, metres
  double dt_s = 0.0;                ///< truth time - pose time, seconds
};

/// A camera pose for drawing: centre and world_from_camera rotation (row-major 3x3).
struct CameraPose {
  int64_t utime = 0;
  std::array<double, 3> position_m{};
  std::array<double, 9> world_from_camera_r{1, 0, 0, 0, 1, 0, 0, 0, 1};
};

/// A derived event of the link-event log.
struct LinkEvent {
  enum class Kind {
    kFirstMessage,    ///< first message ever seen on a channel
    kLinkLost,        ///< a watched channel has been silent longer than the gap threshold
    kLinkBack,        ///< a lost channel delivers again
    kRejects,         ///< a node's reject counter increased
    kCommandSent,     ///< this viewer sent a MISSION_CMD
    kAckAccepted,     ///< a node accepted a command
    kAckRefused,      ///< a node refused a command (text carries the reason)
    kTrackingChange,  ///< pose tracking state changed
    kReset,           ///< pose reset counter increased
    kNodeMessage,     ///< a node reported a new warning or error message
  };
  int64_t recv_utime = 0;  ///< wall time the viewer noticed the event, microseconds
  Kind kind = Kind::kFirstMessage;
  std::string channel;  ///< base channel name the event concerns ("" if none)
  std::string text;     ///< one human-readable line
  /// True for events an operator should notice (lost links, refusals, rejects, warnings).
  bool alarming() const {
    return kind == Kind::kLinkLost || kind == Kind::kRejects || kind == Kind::kAckRefused ||
           kind == Kind::kNodeMessage;
  }
};

/// Per-channel reception statistics.
struct ChannelStats {
  int64_t count = 0;     ///< messages received so far
  double rate_hz = 0.0;  ///< over the last ViewerModelOptions::rate_window_s
  double age_s = -1.0;   ///< since the last message at snapshot time; <0 if none yet
  bool lost = false;     ///< watched channel currently silent beyond the gap threshold
};

/// Everything the viewer draws. Built by ViewerModel::Snapshot(); never modified afterwards.
struct ViewerSnapshot {
  int64_t now_utime = 0;    ///< wall time of the snapshot, microseconds
  int64_t t0_utime = 0;     ///< origin of the time axes (first pose or truth), 0 if none
  bool has_pose = false;    ///< at least one valid pose has arrived
  bool pose_metric = true;  ///< latest pose is FRAME_WORLD_METRIC (else up to scale)

  std::vector<TimedPoint> estimate;  ///< estimated camera centres, oldest first
  std::vector<TimedPoint> truth;     ///< ground-truth camera centres, oldest first
  std::vector<ErrorSample> errors;   ///< estimate vs truth, oldest first
  CameraPose current_camera;         ///< latest valid estimated camera pose
  bool has_truth_camera = false;
  CameraPose truth_camera;  ///< latest ground-truth camera pose

  std::vector<CameraPose> keyframes;             ///< from the latest SLAM_MAP
  std::vector<std::array<float, 3>> map_points;  ///< sample from the latest SLAM_MAP
  int32_t map_total_points = 0;
  bool map_metric = true;

  // Latest SLAM state (POSE and SLAM_STATUS).
  int tracking_state = -1;  ///< pose_t::STATE_*, -1 before any pose
  int32_t reset_counter = 0;
  int32_t tracked_features = 0;
  int32_t num_keyframes = 0;
  int32_t num_map_points = 0;
  float track_ms = 0.0f;
  float processing_ms = 0.0f;
  int64_t images_dropped = 0;

  // Latest telemetry.
  bool has_telemetry = false;
  int mission_state = -1;    ///< telemetry_t::MISSION_*
  int position_source = -1;  ///< telemetry_t::SOURCE_*
  bool estimation_enabled = false;
  int gps_fix = 0;
  double battery_v = 0.0;
  float pose_age_s = -1.0f;

  std::map<std::string, ChannelStats> channels;  ///< by base channel name
  std::vector<LinkEvent> events;                 ///< oldest first, bounded
  int64_t last_command_id = 0;                   ///< 0 before the first command
};

/// Short names for display.
const char* TrackingStateName(int state);
const char* MissionStateName(int state);
const char* PositionSourceName(int source);
const char* CommandTypeName(int type);

}  // namespace evp::gui
