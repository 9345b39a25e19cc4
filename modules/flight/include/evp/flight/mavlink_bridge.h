#pragma once
/// evp-mavlink's node: POSE -> VISION_POSITION_ESTIMATE and/or ODOMETRY to an autopilot over
/// UDP or a serial line (MAVLink 2, own HEARTBEAT at 1 Hz), and the autopilot's HEARTBEAT, ATTITUDE,
/// LOCAL_POSITION_NED, DISTANCE_SENSOR, GPS_RAW_INT, SYS_STATUS -> TELEMETRY.
///
/// Threads: Run() spins the bus on a second thread (POSE into a bounded drop-oldest queue); the
/// calling thread owns the socket, the parser and the autopilot state.

#include <cstdint>
#include <string>
#include <vector>

#include "evp/common/bounded_queue.h"
#include "evp/common/stop_token.h"
#include "evp/flight/mavlink.h"
#include "evp/flight/mavlink_convert.h"
#include "evp/pose_t.hpp"
#include "evp/telemetry_t.hpp"
#include "evp/transport/bus.h"
#include "evp/transport/status_reporter.h"

namespace evp::flight {

struct MavlinkBridgeOptions {
  std::string serial_device = "";       ///< e.g. /dev/ttyACM0; "" = UDP (the fields below)
  int serial_baud = 57600;              ///< 9600 | 19200 | 38400 | 57600 | 115200 | 230400 | 460800 | 921600
  std::string local_host = "0.0.0.0";   ///< address to bind
  int local_port = 14540;               ///< UDP port the autopilot sends to (PX4 offboard link)
  std::string remote_host = "127.0.0.1";
  int remote_port = 14580;              ///< autopilot's port; 0 = reply to the last sender
  int sysid = 1;                        ///< our system id (the vehicle's)
  int compid = 197;                     ///< MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY
  std::string output = "vision_position_estimate";  ///< vision_position_estimate | odometry | both
  double max_rate_hz = 50.0;            ///< poses forwarded per second at most
  double heartbeat_rate_hz = 1.0;
  double telemetry_rate_hz = 50.0;      ///< TELEMETRY while the autopilot is heard
  double autopilot_timeout_s = 2.0;     ///< no autopilot message for this long: no TELEMETRY
  double orientation_sigma_rad = 0.05;  ///< when the pose gives none (<0)
  std::vector<double> camera_offset_m = {0.0, 0.0, 0.0};  ///< camera centre in the body frame
  transport::TransportOptions transport;

  template <class V>
  void Fields(V& v) {
    v("serial_device", serial_device, "\"\" = UDP");
    v("serial_baud", serial_baud, "baud");
    v("local_host", local_host, "");
    v("local_port", local_port, "");
    v("remote_host", remote_host, "");
    v("remote_port", remote_port, "0 = reply to the last sender");
    v("sysid", sysid, "");
    v("compid", compid, "");
    v("output", output, "vision_position_estimate | odometry | both");
    v("max_rate_hz", max_rate_hz, "Hz");
    v("heartbeat_rate_hz", heartbeat_rate_hz, "Hz");
    v("telemetry_rate_hz", telemetry_rate_hz, "Hz");
    v("autopilot_timeout_s", autopilot_timeout_s, "s");
    v("orientation_sigma_rad", orientation_sigma_rad, "rad");
    v("camera_offset_m", camera_offset_m, "m, body x y z");
    v("transport", transport, "");
  }
  void Check() const;
};

class MavlinkBridge {
 public:
  /// Opens the serial line or the UDP socket (throws std::runtime_error if it cannot) and
  /// subscribes to POSE.
  MavlinkBridge(const MavlinkBridgeOptions& options, transport::Bus* bus);
  ~MavlinkBridge();
  MavlinkBridge(const MavlinkBridge&) = delete;
  MavlinkBridge& operator=(const MavlinkBridge&) = delete;

  /// Runs until `stop`; returns within about 0.1 s of it.
  void Run(const StopToken& stop);

  /// The TELEMETRY message for the current autopilot state (public for tests).
  evp::telemetry_t BuildTelemetry(int64_t utime);
  Counters& counters() { return status_.counters(); }
  int local_port() const { return bound_port_; }

 private:
  void SendFrame(uint32_t msgid, const std::vector<uint8_t>& payload);
  void ForwardPose(const evp::pose_t& pose);
  void Receive();
  void OpenSerial();
  void OpenUdp();
  bool serial() const { return !options_.serial_device.empty(); }

  MavlinkBridgeOptions options_;
  transport::Bus* bus_;
  transport::StatusReporter status_;
  BoundedQueue<evp::pose_t> poses_{64, OverflowPolicy::kDropOldest};
  int fd_ = -1;
  int bound_port_ = 0;
  std::vector<uint8_t> remote_addr_;  // sockaddr_in bytes; empty until known
  uint8_t seq_ = 0;
  mavlink::Parser parser_;
  AutopilotState autopilot_;
  int64_t last_autopilot_us_ = -1;
  int64_t last_forward_us_ = -1;
  int64_t newest_pose_utime_ = -1;
  int64_t poses_received_ = 0, poses_rejected_ = 0, poses_forwarded_ = 0;
  int64_t telemetry_seq_ = 0;
};

}  // namespace evp::flight
