#pragma once
/// The simulated drone: quadcopter model, wind, sensors, navigation filter, cascaded
/// controller and the mission state machine, stepped at a fixed rate in simulation time.
/// Pure and deterministic for a seed: no LCM, no threads, no clocks. One thread calls it.
///
/// Mission states and commands (each command is acknowledged, accepted or refused with a reason;
/// a refused command changes nothing):
///   IDLE --configure--> CONFIGURED --start--> TAKING_OFF -> FLYING -> (done) RETURNING -> LANDING
///   -> LANDED (--start flies the configured mission again). stop: TAKING_OFF/FLYING/RETURNING
///   -> PAUSED (decelerate along the path, hover); resume: back to where it paused. return:
///   brake, fly to above take-off, land. land: brake, descend where it is. FAILSAFE: no usable
///   position (estimate stale/lost/not metric for longer than the timeout, or GPS lost when
///   flying on GPS) -> hover level on attitude and baro/range (or on GPS if allowed), then LANDING.
/// Position source: the visual estimate (POSE world_from_camera, metric only, converted to the
/// body with the camera mount) when estimation is enabled and a pose has been aligned; else GPS.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "evp/flight/controller.h"
#include "evp/flight/mission.h"
#include "evp/flight/nav_filter.h"
#include "evp/flight/quad_model.h"
#include "evp/flight/sensors.h"
#include "evp/flight/trajectory.h"
#include "evp/flight/wind.h"

namespace evp::flight {

/// Take-off, landing and path-following parameters.
struct ProfileOptions {
  double takeoff_speed_m_s = 1.0;
  double landing_speed_m_s = 0.8;
  double landing_final_speed_m_s = 0.3;   ///< below landing_final_height_m
  double landing_final_height_m = 1.0;
  double path_accel_m_s2 = 1.5;           ///< along-path acceleration of trajectories
  double brake_accel_m_s2 = 1.5;          ///< deceleration when pausing or before return/land
  std::string on_complete = "return";     ///< after the pattern: return | land | hover
  double landed_height_m = 0.15;          ///< landed when the estimated height is below this...
  double landed_speed_m_s = 0.2;          ///< ... and the vertical speed below this ...
  double landed_confirm_s = 1.0;          ///< ... for this long
  double initial_yaw_deg = 0.0;           ///< heading at take-off and during the mission (from east)
  template <class V>
  void Fields(V& v) {
    v("takeoff_speed_m_s", takeoff_speed_m_s, "m/s");
    v("landing_speed_m_s", landing_speed_m_s, "m/s");
    v("landing_final_speed_m_s", landing_final_speed_m_s, "m/s");
    v("landing_final_height_m", landing_final_height_m, "m");
    v("path_accel_m_s2", path_accel_m_s2, "m/s^2");
    v("brake_accel_m_s2", brake_accel_m_s2, "m/s^2");
    v("on_complete", on_complete, "return | land | hover");
    v("landed_height_m", landed_height_m, "m");
    v("landed_speed_m_s", landed_speed_m_s, "m/s");
    v("landed_confirm_s", landed_confirm_s, "s");
    v("initial_yaw_deg", initial_yaw_deg, "deg");
  }
  void Check() const;
};

/// When and how the drone gives up on its position source.
struct FailsafeOptions {
  double pose_max_age_s = 0.5;      ///< a pose older than this on arrival is rejected as stale
                                    ///< (link_config_t.pose_timeout_s overrides)
  double acquire_timeout_s = 20.0;  ///< after enabling estimation, a first metric pose within this
  double hover_s = 4.0;             ///< failsafe hover before landing
  bool allow_gps = false;           ///< failsafe may hold position on GPS if it has a fix
  double gps_timeout_s = 2.0;       ///< flying on GPS, no fix for this long -> failsafe
  double dead_reckoning_s = 8.0;    ///< without a position, damp the IMU-propagated velocity
                                    ///< for this long, then only hold the attitude level
  std::string vision_alignment = "offset";  ///< offset: shift the visual frame onto the current
                                            ///< estimate at the first pose and at each reset;
                                            ///< none: take it as the take-off frame
  /// Consistency gates of the visual estimate against the IMU-propagated navigation (which
  /// the barometer and range sensor also correct) and the AHRS: a pose whose position is
  /// further than these from the predicted one, or whose tilt differs from the AHRS tilt by
  /// more, is rejected as inconsistent (a wrong map, a scale jump). 0 disables a gate.
  double vision_gate_horizontal_m = 2.0;
  double vision_gate_vertical_m = 1.0;
  double vision_gate_tilt_deg = 10.0;
  template <class V>
  void Fields(V& v) {
    v("pose_max_age_s", pose_max_age_s, "s");
    v("acquire_timeout_s", acquire_timeout_s, "s");
    v("hover_s", hover_s, "s");
    v("allow_gps", allow_gps, "");
    v("gps_timeout_s", gps_timeout_s, "s");
    v("dead_reckoning_s", dead_reckoning_s, "s");
    v("vision_alignment", vision_alignment, "offset | none");
    v("vision_gate_horizontal_m", vision_gate_horizontal_m, "m, 0 = off");
    v("vision_gate_vertical_m", vision_gate_vertical_m, "m, 0 = off");
    v("vision_gate_tilt_deg", vision_gate_tilt_deg, "deg, 0 = off");
  }
  void Check() const;
};

struct FlightOptions {
  double step_hz = 400.0;                 ///< simulation and control rate
  int64_t seed = 1;                       ///< of every random process
  std::string feedback = "estimate";      ///< estimate | truth (controller sees the true state)
  double attitude_noise_rad = 0.002;      ///< error of the attitude estimate, 1 sigma
  std::vector<double> camera_offset_m = {0.0, 0.0, 0.0};  ///< camera centre in the body frame
  QuadOptions quad;
  WindOptions wind;
  SensorOptions sensors;
  NavFilterOptions nav;
  ControllerOptions controller;
  ProfileOptions profile;
  FailsafeOptions failsafe;
  MissionLimits limits;
  template <class V>
  void Fields(V& v) {
    v("step_hz", step_hz, "Hz");
    v("seed", seed, "");
    v("feedback", feedback, "estimate | truth");
    v("attitude_noise_rad", attitude_noise_rad, "rad");
    v("camera_offset_m", camera_offset_m, "m, body x y z");
    v("quad", quad, "");
    v("wind", wind, "");
    v("sensors", sensors, "");
    v("nav", nav, "");
    v("controller", controller, "");
    v("profile", profile, "");
    v("failsafe", failsafe, "");
    v("limits", limits, "");
  }
  void Check() const;
};

enum class MissionState : int8_t {  // values of telemetry_t.MISSION_*
  kIdle = 0, kConfigured = 1, kTakingOff = 2, kFlying = 3, kPaused = 4,
  kReturning = 5, kLanding = 6, kLanded = 7, kFailsafe = 8,
};
enum class PositionSource : int8_t { kGps = 0, kVision = 1, kNone = 2 };  // telemetry_t.SOURCE_*
const char* ToString(MissionState s);

/// Command types, values of mission_cmd_t.TYPE_*.
enum CommandType : int {
  kCmdConfigure = 1, kCmdStart = 2, kCmdStop = 3, kCmdResume = 4, kCmdEnableEstimation = 5,
  kCmdDisableEstimation = 6, kCmdResetSlam = 7, kCmdReturn = 8, kCmdLand = 9,
  kCmdSaveMap = 10, kCmdLoadMap = 11,  ///< SLAM commands, like kCmdResetSlam: not the flight's
};

/// Link settings (link_config_t).
struct LinkSpec {
  double max_image_rate_hz = 0;  ///< not used by the flight
  double pose_timeout_s = 0.5;   ///< replaces failsafe.pose_max_age_s
  double telemetry_rate_hz = 0;  ///< read by the node; 0 = the node's default
};

/// One command from the base station.
struct MissionCommand {
  int64_t id = 0;
  int type = 0;  ///< CommandType; anything else is refused
  bool has_mission = false;
  MissionSpec mission;
  bool has_link = false;
  LinkSpec link;
};

struct CommandAck {
  int64_t id = 0;
  bool accepted = false;
  std::string reason;  ///< "" when accepted
};

/// A visual pose (pose_t): world_from_camera.
struct VisionPose {
  int64_t utime = 0;            ///< capture time of the image, simulation time
  bool metric = true;           ///< FRAME_WORLD_METRIC
  int tracking_state = 1;       ///< pose_t.STATE_*
  int32_t reset_counter = 0;
  Eigen::Vector3d camera_position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond world_from_camera = Eigen::Quaterniond::Identity();
  double position_sigma_m = -1; ///< <0 unknown
};

enum class PoseVerdict {
  kUsed, kIgnored, kNotMetric, kStale, kFuture, kInvalid, kNotTracking,
  kInconsistent,  ///< outside the consistency gates (FailsafeOptions::vision_gate_*)
};
const char* ToString(PoseVerdict v);

/// body_from_camera of the downward camera (docs/architecture.md): camera x = body -y,
/// camera y = body -x, camera z = body -z.
Eigen::Quaterniond BodyFromCameraRotation();

class FlightSim {
 public:
  /// `start_utime` is the simulation time of the first step (the node uses the wall clock).
  FlightSim(const FlightOptions& options, int64_t start_utime = 0);

  /// Advances the simulation by one step of 1/step_hz.
  void Step();
  /// Handles a command now. nullopt: not addressed to the flight (RESET_SLAM, a CONFIGURE with
  /// neither mission nor link): no acknowledgement.
  std::optional<CommandAck> HandleCommand(const MissionCommand& cmd);
  /// Takes a visual pose now.
  PoseVerdict AddPose(const VisionPose& pose);

  // --- observation (telemetry, ground truth, tests) ---
  int64_t utime() const { return utime_; }
  double elapsed_s() const { return elapsed_s_; }
  double dt_s() const { return dt_; }
  MissionState state() const { return state_; }
  PositionSource source() const { return source_; }
  bool estimation_enabled() const { return estimation_enabled_; }
  /// Age of the newest pose received, seconds; <0 if none.
  double pose_age_s() const;
  int64_t poses_received() const { return poses_received_; }
  int64_t poses_rejected() const { return poses_rejected_; }
  /// Poses rejected by the consistency gates (also counted in poses_rejected).
  int64_t poses_inconsistent() const { return poses_inconsistent_; }
  const QuadState& truth() const { return model_.state(); }
  /// Camera pose of the true state: world_from_camera.
  Eigen::Isometry3d TrueWorldFromCamera() const;
  const SensorSuite& sensors() const { return sensors_; }
  /// What the controller flies on (nav filter or truth).
  const NavState& nav() const { return nav_state_; }
  const Reference& reference() const { return reference_; }
  const Eigen::Vector3d& wind() const { return wind_now_; }
  const LinkSpec& link() const { return link_; }
  const std::optional<MissionSpec>& mission() const { return mission_; }
  const FlightOptions& options() const { return options_; }
  /// Human-readable events since the last call (state changes, failsafe reasons).
  std::vector<std::string> TakeEvents();
  /// The last failsafe reason ("" if none).
  const std::string& failsafe_reason() const { return failsafe_reason_; }
  bool armed() const;

  /// Test hook: make the controller hold this reference (state must be airborne).
  void OverrideReference(const Reference& ref);

 private:
  enum class Pending { kNone, kReturn, kLand };
  CommandAck Decide(const MissionCommand& cmd);
  bool Airborne() const;
  bool GpsUsable() const;
  void SetState(MissionState s, const std::string& why = "");
  void UpdateNavigation();
  void UpdateSource();
  void CheckFailsafe();
  /// Why a visual fix (body position in the navigation frame, attitude) fails the consistency
  /// gates, or nullopt if it passes.
  std::optional<std::string> InconsistentPose(const Eigen::Vector3d& position_m,
                                              const Eigen::Quaterniond& world_from_body,
                                              int64_t utime) const;
  void UpdateMission();
  void EnterFailsafe(const std::string& reason);
  void StartLanding(const Eigen::Vector3d& from);
  void StartReturn(const Eigen::Vector3d& from);
  void Event(const std::string& e);
  static int64_t SecondsToUsLocal(double s) { return static_cast<int64_t>(s * 1e6); }
  Eigen::Vector3d HoldPoint() const;

  FlightOptions options_;
  double dt_;
  int64_t start_utime_, utime_;
  double elapsed_s_ = 0;
  int64_t steps_ = 0;
  QuadModel model_;
  WindModel wind_model_;
  SensorSuite sensors_;
  NavFilter nav_filter_;
  Controller controller_;
  std::mt19937_64 ahrs_rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Eigen::Quaterniond body_from_camera_;
  Eigen::Vector3d camera_in_body_;

  NavState nav_state_;
  Reference reference_;
  std::optional<Reference> override_;
  Eigen::Vector3d wind_now_ = Eigen::Vector3d::Zero();

  MissionState state_ = MissionState::kIdle;
  MissionState paused_from_ = MissionState::kFlying;
  PositionSource source_ = PositionSource::kGps;
  std::optional<MissionSpec> mission_;
  LinkSpec link_;
  TrajectoryPlayer player_;
  double takeoff_duration_s_ = 0;
  Pending pending_ = Pending::kNone;
  Eigen::Vector3d home_ = Eigen::Vector3d::Zero();
  double failsafe_since_s_ = 0;
  double no_position_since_s_ = 0;
  std::string failsafe_reason_;
  double landed_candidate_s_ = -1;

  bool estimation_enabled_ = false;
  double estimation_enabled_at_s_ = 0;
  bool vision_aligned_ = false;
  bool vision_failed_ = false;
  int32_t vision_reset_counter_ = 0;
  Eigen::Vector3d vision_offset_ = Eigen::Vector3d::Zero();
  int64_t newest_pose_utime_ = -1;
  int64_t last_good_pose_utime_ = -1;
  bool newest_pose_metric_ = true;
  int newest_pose_state_ = 1;
  int64_t poses_received_ = 0, poses_rejected_ = 0, poses_inconsistent_ = 0;
  bool newest_pose_inconsistent_ = false;  // the newest pose failed a consistency gate
  int64_t last_gps_fix_utime_ = -1;

  std::map<int64_t, CommandAck> acks_by_id_;
  std::deque<int64_t> ack_order_;
  std::vector<std::string> events_;
};

}  // namespace evp::flight
