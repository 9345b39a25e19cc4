#include "evp/flight/mavlink_bridge.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/time.h"
#include "evp/flight/msg_convert.h"
#include "evp/flight/sensors.h"

namespace evp::flight {

namespace {
constexpr uint8_t kMavTypeOnboardController = 18;
constexpr uint8_t kMavAutopilotInvalid = 8;
constexpr uint8_t kMavStateActive = 4;
constexpr uint8_t kModeFlagSafetyArmed = 128;
constexpr int kPollMs = 10;

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: return B0;
  }
}

sockaddr_in MakeAddr(const std::string& host, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
    throw ConfigError("not an IPv4 address: '" + host + "'");
  }
  return a;
}
}  // namespace

void MavlinkBridgeOptions::Check() const {
  EVP_CONFIG_CHECK(local_port >= 0 && local_port < 65536, "local_port in [0, 65535]");
  EVP_CONFIG_CHECK(remote_port >= 0 && remote_port < 65536, "remote_port in [0, 65535]");
  EVP_CONFIG_CHECK(sysid >= 1 && sysid <= 255 && compid >= 1 && compid <= 255,
                   "sysid and compid in [1, 255]");
  EVP_CONFIG_CHECK(output == "vision_position_estimate" || output == "odometry" || output == "both",
                   "output must be vision_position_estimate, odometry or both");
  EVP_CONFIG_CHECK(max_rate_hz > 0 && heartbeat_rate_hz > 0 && telemetry_rate_hz > 0,
                   "rates must be > 0");
  EVP_CONFIG_CHECK(autopilot_timeout_s > 0, "autopilot_timeout_s must be > 0");
  EVP_CONFIG_CHECK(camera_offset_m.size() == 3, "camera_offset_m needs 3 values");
  EVP_CONFIG_CHECK(BaudConstant(serial_baud) != B0, "serial_baud: unsupported rate");
  MakeAddr(local_host, local_port);
  MakeAddr(remote_host, remote_port);
  transport.Check();
}

MavlinkBridge::MavlinkBridge(const MavlinkBridgeOptions& options, transport::Bus* bus)
    : options_(options), bus_(bus), status_(bus, "evp-mavlink") {
  if (serial()) {
    OpenSerial();
  } else {
    OpenUdp();
  }
  bus_->Subscribe<evp::pose_t>(
      channels::kPose, [this](const evp::pose_t& p, const transport::RxInfo&) { poses_.Push(p); },
      100);
}

void MavlinkBridge::OpenSerial() {
  fd_ = open(options_.serial_device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    throw std::runtime_error("cannot open " + options_.serial_device + ": " + std::strerror(errno));
  }
  termios tio{};
  if (tcgetattr(fd_, &tio) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error(options_.serial_device + " is not a serial line: " + why);
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  cfsetispeed(&tio, BaudConstant(options_.serial_baud));
  cfsetospeed(&tio, BaudConstant(options_.serial_baud));
  if (tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error("cannot configure " + options_.serial_device + ": " + why);
  }
}

void MavlinkBridge::OpenUdp() {
  fd_ = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const sockaddr_in local = MakeAddr(options_.local_host, options_.local_port);
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof(local)) != 0) {
    const std::string why = std::strerror(errno);
    close(fd_);
    throw std::runtime_error("cannot bind UDP " + options_.local_host + ":" +
                             std::to_string(options_.local_port) + ": " + why);
  }
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  bound_port_ = ntohs(bound.sin_port);
  if (options_.remote_port != 0) {
    const sockaddr_in r = MakeAddr(options_.remote_host, options_.remote_port);
    remote_addr_.assign(reinterpret_cast<const uint8_t*>(&r),
                        reinterpret_cast<const uint8_t*>(&r) + sizeof(r));
  }
}

MavlinkBridge::~MavlinkBridge() {
  if (fd_ >= 0) close(fd_);
}

void MavlinkBridge::SendFrame(uint32_t msgid, const std::vector<uint8_t>& payload) {
  if (!serial() && remote_addr_.empty()) {
    counters().Add("mavlink.tx.no_peer");
    return;
  }
  const std::vector<uint8_t> f =
      mavlink::EncodeV2(seq_++, static_cast<uint8_t>(options_.sysid),
                        static_cast<uint8_t>(options_.compid), msgid, payload);
  const ssize_t n =
      serial() ? write(fd_, f.data(), f.size())
               : sendto(fd_, f.data(), f.size(), 0,
                        reinterpret_cast<const sockaddr*>(remote_addr_.data()),
                        static_cast<socklen_t>(remote_addr_.size()));
  counters().Add(n == static_cast<ssize_t>(f.size()) ? "mavlink.tx.ok" : "mavlink.tx.error");
}

void MavlinkBridge::ForwardPose(const evp::pose_t& msg) {
  ++poses_received_;
  newest_pose_utime_ = std::max(newest_pose_utime_, msg.header.utime);
  const VisionPose pose = FromMessage(msg);
  if (!pose.metric) {
    ++poses_rejected_;
    counters().Add("poses.not_metric");
    return;
  }
  if (pose.tracking_state != evp::pose_t::STATE_OK &&
      pose.tracking_state != evp::pose_t::STATE_RELOCALIZED) {
    counters().Add("poses.not_tracking");
    return;
  }
  const int64_t now = MonotonicUs();
  if (last_forward_us_ >= 0 && now - last_forward_us_ < 1e6 / options_.max_rate_hz * 0.9) {
    counters().Add("poses.throttled");
    return;
  }
  last_forward_us_ = now;
  const Eigen::Vector3d offset(options_.camera_offset_m[0], options_.camera_offset_m[1],
                               options_.camera_offset_m[2]);
  const double osig = msg.orientation_sigma_rad > 0 ? msg.orientation_sigma_rad
                                                    : options_.orientation_sigma_rad;
  if (options_.output != "odometry") {
    SendFrame(mavlink::kVisionPositionEstimate,
              MakeVisionPositionEstimate(pose, offset, osig).Pack());
  }
  if (options_.output != "vision_position_estimate") {
    SendFrame(mavlink::kOdometry, MakeOdometry(pose, offset, osig).Pack());
  }
  ++poses_forwarded_;
  counters().Add("poses.forwarded");
}

void MavlinkBridge::Receive() {
  uint8_t buf[2048];
  while (true) {
    sockaddr_in from{};
    socklen_t len = sizeof(from);
    const ssize_t n = serial() ? read(fd_, buf, sizeof(buf))
                               : recvfrom(fd_, buf, sizeof(buf), 0,
                                          reinterpret_cast<sockaddr*>(&from), &len);
    if (n <= 0) break;
    if (!serial() && options_.remote_port == 0) {
      remote_addr_.assign(reinterpret_cast<const uint8_t*>(&from),
                          reinterpret_cast<const uint8_t*>(&from) + sizeof(from));
    }
    std::vector<mavlink::Frame> frames;
    const int64_t crc_before = parser_.crc_errors();
    parser_.Feed(buf, static_cast<std::size_t>(n), &frames, /*end_of_datagram=*/!serial());
    if (parser_.crc_errors() > crc_before) counters().Add("mavlink.rx.bad_crc", parser_.crc_errors() - crc_before);
    for (const mavlink::Frame& f : frames) {
      if (f.sysid == options_.sysid && f.compid == options_.compid) continue;  // our own echo
      autopilot_.Apply(f);
      last_autopilot_us_ = MonotonicUs();
      counters().Add("mavlink.rx.ok");
    }
  }
}

evp::telemetry_t MavlinkBridge::BuildTelemetry(int64_t utime) {
  evp::telemetry_t t{};
  t.header.seq = telemetry_seq_++;
  t.header.utime = utime;
  t.header.frame_id = "body";
  t.attitude_wxyz[0] = 1;
  if (autopilot_.attitude) {
    const mavlink::Attitude& a = *autopilot_.attitude;
    // NED/FRD -> ENU/FLU (EnuFluToNedFrd is its own inverse).
    const Eigen::Quaterniond q = EnuFluToNedFrd(FromEulerZyx(a.roll, a.pitch, a.yaw));
    t.attitude_wxyz[0] = q.w();
    t.attitude_wxyz[1] = q.x();
    t.attitude_wxyz[2] = q.y();
    t.attitude_wxyz[3] = q.z();
    t.gyro_rad_s[0] = a.rollspeed;
    t.gyro_rad_s[1] = -a.pitchspeed;
    t.gyro_rad_s[2] = -a.yawspeed;
  }
  if (autopilot_.local_position) t.baro_altitude_m = -autopilot_.local_position->z;
  if (autopilot_.distance) {
    const mavlink::DistanceSensor& d = *autopilot_.distance;
    t.range_valid = d.current_distance >= d.min_distance && d.current_distance <= d.max_distance;
    t.range_m = d.current_distance * 0.01;
  }
  t.gps_fix = evp::telemetry_t::GPS_NONE;
  if (autopilot_.gps) {
    const mavlink::GpsRawInt& g = *autopilot_.gps;
    t.gps_fix = g.fix_type >= 3 ? evp::telemetry_t::GPS_3D
                : g.fix_type == 2 ? evp::telemetry_t::GPS_2D
                                  : evp::telemetry_t::GPS_NONE;
    t.gps_satellites = static_cast<int8_t>(g.satellites_visible == UINT8_MAX ? 0 : g.satellites_visible);
    t.gps_lat_deg = g.lat * 1e-7;
    t.gps_lon_deg = g.lon * 1e-7;
    t.gps_alt_m = (g.alt_ellipsoid != 0 ? g.alt_ellipsoid : g.alt) * 1e-3;
    if (autopilot_.gps_origin && g.fix_type >= 3) {
      const Eigen::Vector3d& o = *autopilot_.gps_origin;
      const Eigen::Vector3d enu = GeodeticToEnu(o.x(), o.y(), o.z(), t.gps_lat_deg, t.gps_lon_deg, t.gps_alt_m);
      for (int i = 0; i < 3; ++i) t.gps_position_m[i] = enu(i);
    }
  }
  if (autopilot_.sys_status) {
    const mavlink::SysStatus& s = *autopilot_.sys_status;
    t.battery_v = s.voltage_battery == UINT16_MAX ? 0.0 : s.voltage_battery * 1e-3;
    t.battery_remaining = s.battery_remaining < 0 ? -1.0f : s.battery_remaining / 100.0f;
  }
  const bool armed = autopilot_.heartbeat && (autopilot_.heartbeat->base_mode & kModeFlagSafetyArmed);
  t.mission_state = armed ? evp::telemetry_t::MISSION_FLYING : evp::telemetry_t::MISSION_IDLE;
  const bool vision = last_forward_us_ >= 0 && MonotonicUs() - last_forward_us_ < 1000000;
  t.position_source = vision ? evp::telemetry_t::SOURCE_VISION
                      : t.gps_fix >= evp::telemetry_t::GPS_2D ? evp::telemetry_t::SOURCE_GPS
                                                              : evp::telemetry_t::SOURCE_NONE;
  t.estimation_enabled = vision;
  t.pose_age_s = newest_pose_utime_ < 0 ? -1.0f : static_cast<float>((utime - newest_pose_utime_) * 1e-6);
  t.poses_received = poses_received_;
  t.poses_rejected = poses_rejected_;
  t.num_acks = 0;
  return t;
}

void MavlinkBridge::Run(const StopToken& stop) {
  StopToken spin_stop;
  std::thread spinner([&] { bus_->SpinUntil(spin_stop, 50); });
  int64_t next_heartbeat = MonotonicUs();
  int64_t next_telemetry = MonotonicUs();
  while (!stop.StopRequested()) {
    pollfd p{fd_, POLLIN, 0};
    poll(&p, 1, kPollMs);  // wakes for datagrams; the timeout serves the timers and the stop
    Receive();
    while (std::optional<evp::pose_t> pose = poses_.TryPop()) ForwardPose(*pose);
    const int64_t now = MonotonicUs();
    if (now >= next_heartbeat) {
      mavlink::Heartbeat hb;
      hb.type = kMavTypeOnboardController;
      hb.autopilot = kMavAutopilotInvalid;
      hb.system_status = kMavStateActive;
      SendFrame(mavlink::kHeartbeat, hb.Pack());
      next_heartbeat = now + static_cast<int64_t>(1e6 / options_.heartbeat_rate_hz);
    }
    if (now >= next_telemetry) {
      next_telemetry = now + static_cast<int64_t>(1e6 / options_.telemetry_rate_hz);
      if (last_autopilot_us_ >= 0 && now - last_autopilot_us_ < options_.autopilot_timeout_s * 1e6) {
        bus_->Publish(channels::kTelemetry, BuildTelemetry(WallTimeUs()));
      }
    }
    status_.MaybePublish();
  }
  spin_stop.RequestStop();
  spinner.join();
}

}  // namespace evp::flight
