#include "evp/flight/flight_sim.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "evp/common/options.h"

namespace evp::flight {

namespace {
constexpr double kDegToRad = M_PI / 180.0;
constexpr int kPoseStateOk = 1;
constexpr int kPoseStateLost = 2;
constexpr int kPoseStateRelocalized = 3;
constexpr std::size_t kMaxRememberedAcks = 256;
constexpr double kLandingTargetBelowGround_m = 0.5;  // descend until contact, not to z = 0

std::string Fmt(double x, int precision = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(precision);
  s << x;
  return s.str();
}
}  // namespace

void ProfileOptions::Check() const {
  EVP_CONFIG_CHECK(takeoff_speed_m_s > 0 && landing_speed_m_s > 0 && landing_final_speed_m_s > 0,
                   "profile speeds must be > 0");
  EVP_CONFIG_CHECK(landing_final_height_m >= 0, "profile.landing_final_height_m must be >= 0");
  EVP_CONFIG_CHECK(path_accel_m_s2 > 0 && brake_accel_m_s2 > 0, "profile accelerations must be > 0");
  EVP_CONFIG_CHECK(on_complete == "return" || on_complete == "land" || on_complete == "hover",
                   "profile.on_complete must be return, land or hover");
  EVP_CONFIG_CHECK(landed_height_m > 0 && landed_speed_m_s > 0 && landed_confirm_s >= 0,
                   "profile landed detection thresholds must be > 0");
  EVP_CONFIG_CHECK(std::isfinite(initial_yaw_deg), "profile.initial_yaw_deg must be finite");
}

void FailsafeOptions::Check() const {
  EVP_CONFIG_CHECK(pose_max_age_s > 0, "failsafe.pose_max_age_s must be > 0");
  EVP_CONFIG_CHECK(acquire_timeout_s > 0, "failsafe.acquire_timeout_s must be > 0");
  EVP_CONFIG_CHECK(hover_s >= 0, "failsafe.hover_s must be >= 0");
  EVP_CONFIG_CHECK(gps_timeout_s > 0, "failsafe.gps_timeout_s must be > 0");
  EVP_CONFIG_CHECK(dead_reckoning_s >= 0, "failsafe.dead_reckoning_s must be >= 0");
  EVP_CONFIG_CHECK(vision_alignment == "offset" || vision_alignment == "none",
                   "failsafe.vision_alignment must be offset or none");
  EVP_CONFIG_CHECK(vision_gate_horizontal_m >= 0 && vision_gate_vertical_m >= 0 &&
                       vision_gate_tilt_deg >= 0 && vision_gate_tilt_deg < 90,
                   "failsafe.vision_gate_* must be >= 0 (tilt < 90 deg)");
}

void FlightOptions::Check() const {
  EVP_CONFIG_CHECK(step_hz >= 200 && step_hz <= 5000, "step_hz in [200, 5000]");
  EVP_CONFIG_CHECK(feedback == "estimate" || feedback == "truth", "feedback must be estimate or truth");
  EVP_CONFIG_CHECK(attitude_noise_rad >= 0, "attitude_noise_rad must be >= 0");
  EVP_CONFIG_CHECK(camera_offset_m.size() == 3, "camera_offset_m needs 3 values");
  quad.Check();
  wind.Check();
  sensors.Check();
  nav.Check();
  controller.Check();
  profile.Check();
  failsafe.Check();
  limits.Check();
}

const char* ToString(MissionState s) {
  switch (s) {
    case MissionState::kIdle: return "IDLE";
    case MissionState::kConfigured: return "CONFIGURED";
    case MissionState::kTakingOff: return "TAKING_OFF";
    case MissionState::kFlying: return "FLYING";
    case MissionState::kPaused: return "PAUSED";
    case MissionState::kReturning: return "RETURNING";
    case MissionState::kLanding: return "LANDING";
    case MissionState::kLanded: return "LANDED";
    case MissionState::kFailsafe: return "FAILSAFE";
  }
  return "?";
}

const char* ToString(PoseVerdict v) {
  switch (v) {
    case PoseVerdict::kUsed: return "used";
    case PoseVerdict::kIgnored: return "ignored";
    case PoseVerdict::kNotMetric: return "not_metric";
    case PoseVerdict::kStale: return "stale";
    case PoseVerdict::kFuture: return "future";
    case PoseVerdict::kInvalid: return "invalid";
    case PoseVerdict::kNotTracking: return "not_tracking";
    case PoseVerdict::kInconsistent: return "inconsistent";
  }
  return "?";
}

Eigen::Quaterniond BodyFromCameraRotation() {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(-1, 0, 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  return Eigen::Quaterniond(r);
}

FlightSim::FlightSim(const FlightOptions& options, int64_t start_utime)
    : options_(options),
      dt_(1.0 / options.step_hz),
      start_utime_(start_utime),
      utime_(start_utime),
      model_(options.quad),
      wind_model_(options.wind, static_cast<uint64_t>(options.seed) * 3 + 1),
      sensors_(options.sensors, static_cast<uint64_t>(options.seed) * 3 + 2),
      nav_filter_(options.nav),
      controller_(options.controller, options.quad),
      ahrs_rng_(static_cast<uint64_t>(options.seed) * 3 + 3),
      body_from_camera_(BodyFromCameraRotation()),
      camera_in_body_(options.camera_offset_m[0], options.camera_offset_m[1],
                      options.camera_offset_m[2]) {
  options_.Check();
  const double yaw = options.profile.initial_yaw_deg * kDegToRad;
  model_.mutable_state().world_from_body =
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  link_.pose_timeout_s = options.failsafe.pose_max_age_s;
  nav_filter_.Reset(Eigen::Vector3d::Zero(), utime_);
  nav_state_.world_from_body = model_.state().world_from_body;
  reference_.yaw_rad = yaw;
}

bool FlightSim::Airborne() const {
  switch (state_) {
    case MissionState::kTakingOff:
    case MissionState::kFlying:
    case MissionState::kPaused:
    case MissionState::kReturning:
    case MissionState::kLanding:
    case MissionState::kFailsafe:
      return true;
    default:
      return false;
  }
}

bool FlightSim::armed() const { return Airborne(); }

bool FlightSim::GpsUsable() const {
  return last_gps_fix_utime_ >= 0 &&
         utime_ - last_gps_fix_utime_ <= SecondsToUsLocal(options_.failsafe.gps_timeout_s);
}

double FlightSim::pose_age_s() const {
  if (newest_pose_utime_ < 0) return -1.0;
  return std::max(0.0, (utime_ - newest_pose_utime_) * 1e-6);
}

Eigen::Isometry3d FlightSim::TrueWorldFromCamera() const {
  const QuadState& s = model_.state();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (s.world_from_body * body_from_camera_).toRotationMatrix();
  t.translation() = s.position_m + s.world_from_body * camera_in_body_;
  return t;
}

std::vector<std::string> FlightSim::TakeEvents() {
  std::vector<std::string> e;
  e.swap(events_);
  return e;
}

void FlightSim::Event(const std::string& e) {
  events_.push_back("t=" + Fmt(elapsed_s_) + " s: " + e);
}

void FlightSim::SetState(MissionState s, const std::string& why) {
  if (s == state_) return;
  Event(std::string("state ") + ToString(state_) + " -> " + ToString(s) +
        (why.empty() ? "" : " (" + why + ")"));
  const bool was_armed = armed();
  state_ = s;
  if (!was_armed && armed()) controller_.Reset();
  landed_candidate_s_ = -1;
}

void FlightSim::OverrideReference(const Reference& ref) {
  override_ = ref;
  if (!Airborne()) SetState(MissionState::kFlying, "reference override");
}

void FlightSim::Step() {
  wind_now_ = wind_model_.Step(dt_);
  sensors_.Sample(model_, utime_, elapsed_s_, dt_, armed());
  if (sensors_.gps().fresh && sensors_.gps().fix == GpsFix::k3d) last_gps_fix_utime_ = utime_;
  UpdateNavigation();
  UpdateSource();
  UpdateMission();
  Eigen::Vector4d rotors = Eigen::Vector4d::Zero();
  if (armed()) {
    ControlMode mode = ControlMode::kPosition;
    if (source_ == PositionSource::kNone && options_.feedback != "truth" && !override_) {
      mode = elapsed_s_ - no_position_since_s_ < options_.failsafe.dead_reckoning_s
                 ? ControlMode::kVelocityHold
                 : ControlMode::kLevelAltitudeHold;
    }
    rotors = controller_.Update(nav_state_, reference_, mode, dt_);
  }
  model_.Step(rotors, wind_now_, dt_);
  ++steps_;
  elapsed_s_ = steps_ * dt_;
  utime_ = start_utime_ + static_cast<int64_t>(std::llround(elapsed_s_ * 1e6));
}

void FlightSim::UpdateNavigation() {
  const QuadState& truth = model_.state();
  // Attitude estimate: the truth with a small random error (an idealised AHRS).
  const Eigen::Vector3d err(normal_(ahrs_rng_), normal_(ahrs_rng_), normal_(ahrs_rng_));
  const Eigen::Vector3d e = err * options_.attitude_noise_rad;
  Eigen::Quaterniond q_est = truth.world_from_body;
  if (e.norm() > 0) q_est = q_est * Eigen::Quaterniond(Eigen::AngleAxisd(e.norm(), e.normalized()));
  q_est.normalize();

  const Eigen::Vector3d accel_world =
      q_est * sensors_.imu().accel_m_s2 - Eigen::Vector3d(0, 0, options_.quad.gravity_m_s2);
  if (!armed()) {
    // On the ground and disarmed: at rest (zero-velocity update, learns the bias).
    nav_filter_.ZeroVelocityUpdate(accel_world, dt_, utime_);
  } else {
    nav_filter_.Predict(accel_world, dt_, utime_);
  }
  const NavFilterOptions& no = options_.nav;
  const GpsFix& gps = sensors_.gps();
  const bool gps_in_use = source_ == PositionSource::kGps;
  if (gps.fresh && gps.fix == GpsFix::k3d && gps_in_use) {
    nav_filter_.UpdateAxis(0, gps.position_m.x(), no.gps_sigma_m, gps.utime);
    nav_filter_.UpdateAxis(1, gps.position_m.y(), no.gps_sigma_m, gps.utime);
    nav_filter_.UpdateAxis(2, gps.position_m.z(), 1.5 * no.gps_sigma_m, gps.utime);
  }
  if (sensors_.baro_fresh()) {
    nav_filter_.UpdateAxis(2, sensors_.baro_altitude_m(), no.baro_sigma_m, utime_);
  }
  if (sensors_.range_fresh() && sensors_.range_valid()) {
    const double cos_tilt = (q_est * Eigen::Vector3d::UnitZ()).z();
    nav_filter_.UpdateAxis(2, sensors_.range_m() * cos_tilt, no.range_sigma_m, utime_);
  }

  if (options_.feedback == "truth") {
    nav_state_.position_m = truth.position_m;
    nav_state_.velocity_m_s = truth.velocity_m_s;
    nav_state_.world_from_body = truth.world_from_body;
    nav_state_.rate_rad_s = truth.angular_rate_rad_s;
  } else {
    nav_state_.position_m = nav_filter_.position();
    nav_state_.velocity_m_s = nav_filter_.velocity();
    nav_state_.world_from_body = q_est;
    nav_state_.rate_rad_s = sensors_.imu().gyro_rad_s;
  }
}

void FlightSim::UpdateSource() {
  CheckFailsafe();
  const bool gps_ok = GpsUsable();
  PositionSource src;
  if (estimation_enabled_ && vision_aligned_ && !vision_failed_) {
    src = PositionSource::kVision;
  } else if (state_ == MissionState::kFailsafe || vision_failed_) {
    src = options_.failsafe.allow_gps && gps_ok ? PositionSource::kGps : PositionSource::kNone;
  } else {
    src = gps_ok ? PositionSource::kGps : PositionSource::kNone;
  }
  if (src != source_) {
    static const char* names[] = {"GPS", "VISION", "NONE"};
    Event(std::string("position source ") + names[static_cast<int>(source_)] + " -> " +
          names[static_cast<int>(src)]);
    source_ = src;
    if (src == PositionSource::kNone) no_position_since_s_ = elapsed_s_;
  }
}

void FlightSim::CheckFailsafe() {
  const bool gps_ok = GpsUsable();
  // Failsafe triggers, while flying a mission.
  const bool flying = state_ == MissionState::kTakingOff || state_ == MissionState::kFlying ||
                      state_ == MissionState::kPaused || state_ == MissionState::kReturning;
  if (!flying || override_) return;
  const double timeout = mission_ ? mission_->estimate_timeout_s : 1.0;
  if (estimation_enabled_) {
    if (vision_aligned_) {
      const double age = (utime_ - last_good_pose_utime_) * 1e-6;
      if (age > timeout) {
        std::string why;
        if (!newest_pose_metric_) {
          why = "pose not metric (FRAME_FIRST_CAMERA_UP_TO_SCALE) for " + Fmt(age) + " s";
        } else if (newest_pose_inconsistent_) {
          why = "visual estimate inconsistent with the IMU, baro and range for " + Fmt(age) + " s";
        } else if (newest_pose_state_ == kPoseStateLost) {
          why = "tracking lost for " + Fmt(age) + " s";
        } else {
          why = "estimate stale: no usable pose for " + Fmt(age) + " s";
        }
        EnterFailsafe(why);
      }
    } else if (elapsed_s_ - estimation_enabled_at_s_ > options_.failsafe.acquire_timeout_s) {
      EnterFailsafe("no usable metric pose within " + Fmt(options_.failsafe.acquire_timeout_s, 1) +
                    " s of enabling estimation");
    } else if (!gps_ok && last_gps_fix_utime_ >= 0 &&
               (utime_ - last_gps_fix_utime_) * 1e-6 > options_.failsafe.gps_timeout_s + timeout) {
      EnterFailsafe("no position: GPS lost and no estimate yet");
    }
  } else if (!gps_ok) {
    EnterFailsafe("GPS lost for more than " + Fmt(options_.failsafe.gps_timeout_s, 1) + " s");
  }
}

void FlightSim::EnterFailsafe(const std::string& reason) {
  failsafe_reason_ = reason;
  failsafe_since_s_ = elapsed_s_;
  pending_ = Pending::kNone;
  vision_failed_ = estimation_enabled_;
  SetState(MissionState::kFailsafe, reason);
  Trajectory hold(reference_.yaw_rad);
  hold.AddHold(HoldPoint(), std::max(options_.failsafe.hover_s, dt_));
  player_ = TrajectoryPlayer(hold, options_.profile.brake_accel_m_s2);
}

Eigen::Vector3d FlightSim::HoldPoint() const { return nav_state_.position_m; }

void FlightSim::StartLanding(const Eigen::Vector3d& from) {
  const ProfileOptions& p = options_.profile;
  Trajectory t(reference_.yaw_rad);
  Eigen::Vector3d at = from;
  if (at.z() > p.landing_final_height_m) {
    const Eigen::Vector3d low(at.x(), at.y(), p.landing_final_height_m);
    t.AddLine(at, low, p.landing_speed_m_s, p.path_accel_m_s2);
    at = low;
  }
  t.AddLine(at, Eigen::Vector3d(at.x(), at.y(), -kLandingTargetBelowGround_m),
            p.landing_final_speed_m_s, p.path_accel_m_s2);
  player_ = TrajectoryPlayer(t, p.brake_accel_m_s2);
  pending_ = Pending::kNone;
  SetState(MissionState::kLanding);
}

void FlightSim::StartReturn(const Eigen::Vector3d& from) {
  Trajectory t(reference_.yaw_rad);
  const double speed = mission_ ? mission_->speed_m_s : 2.0;
  t.AddLine(from, Eigen::Vector3d(home_.x(), home_.y(), from.z()), speed,
            options_.profile.path_accel_m_s2);
  t.AddHold(Eigen::Vector3d(home_.x(), home_.y(), from.z()), 0.5);
  player_ = TrajectoryPlayer(t, options_.profile.brake_accel_m_s2);
  pending_ = Pending::kNone;
  SetState(MissionState::kReturning);
}

void FlightSim::UpdateMission() {
  if (override_) {
    reference_ = *override_;
    return;
  }
  if (!Airborne()) {
    reference_.position_m = nav_state_.position_m;
    reference_.velocity_m_s.setZero();
    reference_.accel_m_s2.setZero();
    return;
  }
  reference_ = player_.Step(dt_);
  const ProfileOptions& p = options_.profile;
  switch (state_) {
    case MissionState::kTakingOff:
      if (player_.tau() >= takeoff_duration_s_) SetState(MissionState::kFlying, "take-off done");
      break;
    case MissionState::kFlying:
      if (player_.done()) {
        if (p.on_complete == "return") {
          Event("mission complete");
          StartReturn(reference_.position_m);
        } else if (p.on_complete == "land") {
          Event("mission complete");
          StartLanding(reference_.position_m);
        }
      }
      break;
    case MissionState::kReturning:
      if (pending_ == Pending::kReturn) {
        if (player_.stopped()) StartReturn(reference_.position_m);
      } else if (player_.done()) {
        StartLanding(reference_.position_m);
      }
      break;
    case MissionState::kLanding:
      if (pending_ == Pending::kLand && player_.stopped()) StartLanding(reference_.position_m);
      break;
    case MissionState::kFailsafe:
      if (elapsed_s_ - failsafe_since_s_ >= options_.failsafe.hover_s) {
        StartLanding(player_.current().position_m);
      }
      break;
    default:
      break;
  }
  if (state_ == MissionState::kLanding && pending_ == Pending::kNone) {
    const bool low = nav_state_.position_m.z() < p.landed_height_m &&
                     std::abs(nav_state_.velocity_m_s.z()) < p.landed_speed_m_s;
    if (!low) {
      landed_candidate_s_ = -1;
    } else if (landed_candidate_s_ < 0) {
      landed_candidate_s_ = elapsed_s_;
    } else if (elapsed_s_ - landed_candidate_s_ >= p.landed_confirm_s) {
      SetState(MissionState::kLanded, "touchdown");
    }
  }
}

std::optional<CommandAck> FlightSim::HandleCommand(const MissionCommand& cmd) {
  if (cmd.type == kCmdResetSlam || cmd.type == kCmdSaveMap || cmd.type == kCmdLoadMap) {
    return std::nullopt;  // the SLAM's commands: evp-slam answers them
  }
  if (cmd.type == kCmdConfigure && !cmd.has_mission && !cmd.has_link) return std::nullopt;
  if (cmd.id > 0) {
    auto it = acks_by_id_.find(cmd.id);
    if (it != acks_by_id_.end()) return it->second;  // a retransmission: same answer, not redone
  }
  CommandAck ack = Decide(cmd);
  ack.id = cmd.id;
  ack.accepted = ack.reason.empty();
  Event(std::string("command ") + std::to_string(cmd.id) + " type " + std::to_string(cmd.type) +
        (ack.accepted ? " accepted" : " refused: " + ack.reason));
  if (cmd.id > 0) {
    acks_by_id_[cmd.id] = ack;
    ack_order_.push_back(cmd.id);
    while (ack_order_.size() > kMaxRememberedAcks) {
      acks_by_id_.erase(ack_order_.front());
      ack_order_.pop_front();
    }
  }
  return ack;
}

CommandAck FlightSim::Decide(const MissionCommand& cmd) {
  CommandAck a;
  auto refuse = [&](const std::string& why) {
    a.reason = why;
    return a;
  };
  const std::string in_state = std::string(" (state ") + ToString(state_) + ")";
  if (cmd.id <= 0) return refuse("command_id must be > 0");
  switch (cmd.type) {
    case kCmdConfigure: {
      if (Airborne()) return refuse("configure while airborne" + in_state + "; land first");
      if (cmd.has_mission) {
        if (auto why = ValidateMission(cmd.mission, options_.limits)) return refuse("mission: " + *why);
      }
      if (cmd.has_link) {
        const LinkSpec& l = cmd.link;
        if (!std::isfinite(l.pose_timeout_s) || l.pose_timeout_s <= 0 || l.pose_timeout_s > 10) {
          return refuse("link: pose_timeout_s " + Fmt(l.pose_timeout_s) + " out of range (0, 10] s");
        }
        if (!std::isfinite(l.telemetry_rate_hz) ||
            (l.telemetry_rate_hz != 0 && (l.telemetry_rate_hz < 50 || l.telemetry_rate_hz > 400))) {
          return refuse("link: telemetry_rate_hz " + Fmt(l.telemetry_rate_hz) +
                        " out of range [50, 400] Hz (0 = unchanged)");
        }
        if (!std::isfinite(l.max_image_rate_hz)) return refuse("link: max_image_rate_hz not finite");
        const double rate = link_.telemetry_rate_hz;
        link_ = l;
        if (l.telemetry_rate_hz == 0) link_.telemetry_rate_hz = rate;
      }
      if (cmd.has_mission) {
        mission_ = cmd.mission;
        SetState(MissionState::kConfigured, "mission " + cmd.mission.pattern);
      }
      return a;
    }
    case kCmdStart: {
      if (Airborne()) return refuse("start while airborne" + in_state);
      if (!mission_) return refuse("start while not configured");
      if (!estimation_enabled_ && !GpsUsable()) {
        return refuse("no position source: GPS unavailable and estimation disabled");
      }
      home_ = nav_state_.position_m;
      Trajectory t(reference_.yaw_rad);
      const Eigen::Vector3d top(home_.x(), home_.y(), mission_->altitude_m);
      t.AddLine(home_, top, options_.profile.takeoff_speed_m_s, options_.profile.path_accel_m_s2);
      takeoff_duration_s_ = t.duration();
      AppendMissionTrajectory(*mission_, top, options_.profile.path_accel_m_s2, &t);
      player_ = TrajectoryPlayer(t, options_.profile.brake_accel_m_s2);
      pending_ = Pending::kNone;
      SetState(MissionState::kTakingOff, "start");
      return a;
    }
    case kCmdStop: {
      if (state_ == MissionState::kPaused) return a;
      if (state_ != MissionState::kTakingOff && state_ != MissionState::kFlying &&
          state_ != MissionState::kReturning) {
        return refuse("stop while not flying a mission" + in_state);
      }
      paused_from_ = state_;
      player_.Brake();
      SetState(MissionState::kPaused, "stop");
      return a;
    }
    case kCmdResume: {
      if (state_ != MissionState::kPaused) return refuse("resume without a paused mission" + in_state);
      if (pending_ == Pending::kNone) player_.Go();
      SetState(paused_from_, "resume");
      return a;
    }
    case kCmdEnableEstimation: {
      if (state_ == MissionState::kFailsafe) return refuse("estimation change during failsafe");
      const double age = pose_age_s();
      if (age >= 0 && age <= link_.pose_timeout_s && !newest_pose_metric_) {
        return refuse("pose is not metric (FRAME_FIRST_CAMERA_UP_TO_SCALE): cannot fly on it");
      }
      if (estimation_enabled_) return a;
      estimation_enabled_ = true;
      estimation_enabled_at_s_ = elapsed_s_;
      vision_aligned_ = false;
      vision_failed_ = false;
      Event("estimation enabled");
      return a;
    }
    case kCmdDisableEstimation: {
      if (state_ == MissionState::kFailsafe) return refuse("estimation change during failsafe");
      if (Airborne() && !GpsUsable()) return refuse("disable estimation while GPS is unavailable");
      estimation_enabled_ = false;
      vision_aligned_ = false;
      vision_failed_ = false;
      Event("estimation disabled");
      return a;
    }
    case kCmdReturn: {
      if (state_ == MissionState::kReturning) return a;
      if (!Airborne()) return refuse("return while not airborne" + in_state);
      if (state_ == MissionState::kLanding) return refuse("return while landing");
      if (state_ == MissionState::kFailsafe) return refuse("return during failsafe: no usable position");
      pending_ = Pending::kReturn;
      player_.Brake();
      SetState(MissionState::kReturning, "return");
      return a;
    }
    case kCmdLand: {
      if (state_ == MissionState::kLanding) return a;
      if (!Airborne()) return refuse("land while not airborne" + in_state);
      if (state_ == MissionState::kFailsafe) {
        StartLanding(player_.current().position_m);
        return a;
      }
      pending_ = Pending::kLand;
      player_.Brake();
      SetState(MissionState::kLanding, "land");
      return a;
    }
    default:
      return refuse("unknown command type " + std::to_string(cmd.type));
  }
}

PoseVerdict FlightSim::AddPose(const VisionPose& pose) {
  ++poses_received_;
  const Eigen::Vector4d q(pose.world_from_camera.w(), pose.world_from_camera.x(),
                          pose.world_from_camera.y(), pose.world_from_camera.z());
  if (!pose.camera_position_m.allFinite() || !q.allFinite() || std::abs(q.norm() - 1.0) > 1e-3) {
    ++poses_rejected_;
    return PoseVerdict::kInvalid;
  }
  if (pose.utime > utime_ + SecondsToUsLocal(options_.failsafe.pose_max_age_s)) {
    ++poses_rejected_;
    return PoseVerdict::kFuture;
  }
  if (pose.utime >= newest_pose_utime_) {
    newest_pose_utime_ = pose.utime;
    newest_pose_metric_ = pose.metric;
    newest_pose_state_ = pose.tracking_state;
  }
  if ((utime_ - pose.utime) * 1e-6 > link_.pose_timeout_s) {
    ++poses_rejected_;
    return PoseVerdict::kStale;
  }
  if (!pose.metric) {
    ++poses_rejected_;
    return PoseVerdict::kNotMetric;
  }
  if (pose.tracking_state != kPoseStateOk && pose.tracking_state != kPoseStateRelocalized) {
    return PoseVerdict::kNotTracking;
  }
  if (!estimation_enabled_ || vision_failed_) return PoseVerdict::kIgnored;

  const Eigen::Quaterniond world_from_body =
      (pose.world_from_camera.normalized() * body_from_camera_.conjugate()).normalized();
  const Eigen::Vector3d body_position = pose.camera_position_m - world_from_body * camera_in_body_;
  if (!vision_aligned_ || pose.reset_counter != vision_reset_counter_ ||
      pose.tracking_state == kPoseStateRelocalized) {
    vision_offset_ = options_.failsafe.vision_alignment == "offset"
                         ? Eigen::Vector3d(nav_filter_.PositionAt(pose.utime) - body_position)
                         : Eigen::Vector3d::Zero();
    Event("visual frame aligned (reset counter " + std::to_string(pose.reset_counter) +
          ", offset " + Fmt(vision_offset_.x()) + " " + Fmt(vision_offset_.y()) + " " +
          Fmt(vision_offset_.z()) + " m)");
    vision_aligned_ = true;
    vision_reset_counter_ = pose.reset_counter;
  }
  const Eigen::Vector3d z = body_position + vision_offset_;
  if (const std::optional<std::string> why = InconsistentPose(z, world_from_body, pose.utime)) {
    ++poses_rejected_;
    ++poses_inconsistent_;
    if (!newest_pose_inconsistent_) Event("visual pose rejected: " + *why);
    newest_pose_inconsistent_ = true;
    return PoseVerdict::kInconsistent;
  }
  newest_pose_inconsistent_ = false;
  const double sigma = pose.position_sigma_m > 0 ? pose.position_sigma_m : options_.nav.vision_sigma_m;
  for (int i = 0; i < 3; ++i) nav_filter_.UpdateAxis(i, z(i), sigma, pose.utime);
  last_good_pose_utime_ = std::max(last_good_pose_utime_, pose.utime);
  return PoseVerdict::kUsed;
}

std::optional<std::string> FlightSim::InconsistentPose(const Eigen::Vector3d& position_m,
                                                       const Eigen::Quaterniond& world_from_body,
                                                       int64_t utime) const {
  const FailsafeOptions& g = options_.failsafe;
  const Eigen::Vector3d innovation = position_m - nav_filter_.PositionAt(utime);
  if (g.vision_gate_horizontal_m > 0 && innovation.head<2>().norm() > g.vision_gate_horizontal_m) {
    return Fmt(innovation.head<2>().norm()) + " m horizontally from the predicted position";
  }
  if (g.vision_gate_vertical_m > 0 && std::abs(innovation.z()) > g.vision_gate_vertical_m) {
    return Fmt(innovation.z()) + " m vertically from the predicted position (baro, range)";
  }
  if (g.vision_gate_tilt_deg > 0) {
    // Tilt: the angle between the body z axes (yaw does not enter).
    const Eigen::Vector3d z_vision = world_from_body * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d z_ahrs = nav_state_.world_from_body * Eigen::Vector3d::UnitZ();
    const double tilt_deg = std::acos(std::clamp(z_vision.dot(z_ahrs), -1.0, 1.0)) * 180.0 / M_PI;
    if (tilt_deg > g.vision_gate_tilt_deg) return "tilt " + Fmt(tilt_deg) + " deg from the AHRS";
  }
  return std::nullopt;
}

}  // namespace evp::flight
