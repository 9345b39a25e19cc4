#pragma once
/// MAVLink 2 (and v1 for reading) framing written from the specification: frame layout, CRC-16/
/// MCRF4XX seeded with each message's CRC_EXTRA, payload truncation of trailing zero bytes,
/// sequence numbers; and the few common.xml messages the autopilot bridge needs. Pure: bytes
/// in, bytes out. Wire order of fields: by type size, largest first, extensions last.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace evp::flight::mavlink {

/// CRC-16/MCRF4XX (X.25 accumulate as in the MAVLink spec): poly 0x1021 reflected, init 0xFFFF.
uint16_t Crc16(const uint8_t* data, std::size_t n, uint16_t crc = 0xFFFF);
uint16_t CrcAccumulate(uint8_t byte, uint16_t crc);

/// Static facts of one message type.
struct MessageInfo {
  uint32_t id;
  const char* name;
  uint8_t crc_extra;
  uint8_t min_length;  ///< payload bytes without extension fields
  uint8_t max_length;  ///< with extension fields
};
/// Info for a message the bridge knows; nullptr otherwise.
const MessageInfo* FindMessage(uint32_t id);

/// One frame's content.
struct Frame {
  uint8_t version = 2;  ///< 1 or 2
  uint8_t seq = 0;
  uint8_t sysid = 0;
  uint8_t compid = 0;
  uint32_t msgid = 0;
  bool signed_frame = false;
  std::vector<uint8_t> payload;  ///< as received (MAVLink 2: possibly truncated)
};

/// A MAVLink 2 frame (unsigned) with `payload` truncated of trailing zeros (at least one byte
/// kept). The message must be known (FindMessage).
std::vector<uint8_t> EncodeV2(uint8_t seq, uint8_t sysid, uint8_t compid, uint32_t msgid,
                              std::vector<uint8_t> payload);

/// Byte stream -> frames. Frames of unknown messages cannot be CRC-checked and are skipped
/// (counted); bad CRCs are counted and the parser resynchronises on the next start byte.
class Parser {
 public:
  /// Appends the complete, CRC-valid frames in `data` to `out`. A byte stream (serial) keeps
  /// an incomplete frame for the next call; with `end_of_datagram` (UDP, where frames never
  /// span datagrams) what is left is re-scanned from its next start byte, so that a false start
  /// byte with a large length cannot swallow the frames behind it.
  void Feed(const uint8_t* data, std::size_t n, std::vector<Frame>* out,
            bool end_of_datagram = false);
  int64_t crc_errors() const { return crc_errors_; }
  int64_t unknown_messages() const { return unknown_; }
  int64_t bytes_skipped() const { return skipped_; }

 private:
  /// Parses the frame candidate at *at (skipping to a start byte first); false if it needs
  /// more bytes.
  bool ScanOne(std::size_t* at, std::vector<Frame>* out);
  std::vector<uint8_t> buf_;
  int64_t crc_errors_ = 0, unknown_ = 0, skipped_ = 0;
};

/// Little-endian payload writer / reader (reads past the end yield zeros: truncated payloads).
class Writer {
 public:
  template <class T>
  Writer& Put(T value);
  std::vector<uint8_t> bytes;
};
class Reader {
 public:
  explicit Reader(const std::vector<uint8_t>& payload) : p_(payload) {}
  template <class T>
  T Get();

 private:
  const std::vector<uint8_t>& p_;
  std::size_t at_ = 0;
};

// --- messages (common.xml). Units as on the wire. ---

constexpr uint32_t kHeartbeat = 0, kSysStatus = 1, kGpsRawInt = 24, kAttitude = 30,
                   kLocalPositionNed = 32, kVisionPositionEstimate = 102, kDistanceSensor = 132,
                   kOdometry = 331;

struct Heartbeat {
  uint32_t custom_mode = 0;
  uint8_t type = 0, autopilot = 0, base_mode = 0, system_status = 0, mavlink_version = 3;
  std::vector<uint8_t> Pack() const;
  static Heartbeat Unpack(const std::vector<uint8_t>& p);
};

struct SysStatus {
  uint32_t sensors_present = 0, sensors_enabled = 0, sensors_health = 0;
  uint16_t load = 0;             ///< 0.1 %
  uint16_t voltage_battery = 0;  ///< mV, UINT16_MAX unknown
  int16_t current_battery = -1;  ///< cA, -1 unknown
  uint16_t drop_rate_comm = 0, errors_comm = 0, errors_count[4] = {0, 0, 0, 0};
  int8_t battery_remaining = -1; ///< %, -1 unknown
  std::vector<uint8_t> Pack() const;
  static SysStatus Unpack(const std::vector<uint8_t>& p);
};

struct GpsRawInt {
  uint64_t time_usec = 0;
  int32_t lat = 0, lon = 0;  ///< degE7
  int32_t alt = 0;           ///< mm above MSL
  uint16_t eph = UINT16_MAX, epv = UINT16_MAX, vel = UINT16_MAX, cog = UINT16_MAX;
  uint8_t fix_type = 0;      ///< GPS_FIX_TYPE: 0 no GPS, 1 no fix, 2 2D, 3 3D, ...
  uint8_t satellites_visible = UINT8_MAX;
  int32_t alt_ellipsoid = 0; ///< extension, mm
  std::vector<uint8_t> Pack() const;
  static GpsRawInt Unpack(const std::vector<uint8_t>& p);
};

struct Attitude {
  uint32_t time_boot_ms = 0;
  float roll = 0, pitch = 0, yaw = 0;                ///< rad, FRD body in NED
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0; ///< rad/s
  std::vector<uint8_t> Pack() const;
  static Attitude Unpack(const std::vector<uint8_t>& p);
};

struct LocalPositionNed {
  uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0;  ///< m, m/s, NED
  std::vector<uint8_t> Pack() const;
  static LocalPositionNed Unpack(const std::vector<uint8_t>& p);
};

struct VisionPositionEstimate {
  uint64_t usec = 0;
  float x = 0, y = 0, z = 0;           ///< m, NED (local frame)
  float roll = 0, pitch = 0, yaw = 0;  ///< rad
  float covariance[21] = {};           ///< upper triangle of the 6x6 pose covariance; [0] NaN unknown
  uint8_t reset_counter = 0;
  std::vector<uint8_t> Pack() const;
  static VisionPositionEstimate Unpack(const std::vector<uint8_t>& p);
};

struct DistanceSensor {
  uint32_t time_boot_ms = 0;
  uint16_t min_distance = 0, max_distance = 0, current_distance = 0;  ///< cm
  uint8_t type = 0, id = 0, orientation = 25;  ///< 25 = MAV_SENSOR_ROTATION_PITCH_270 (down)
  uint8_t covariance = UINT8_MAX;
  std::vector<uint8_t> Pack() const;
  static DistanceSensor Unpack(const std::vector<uint8_t>& p);
};

struct Odometry {
  uint64_t time_usec = 0;
  float x = 0, y = 0, z = 0;
  float q[4] = {1, 0, 0, 0};  ///< w x y z, FRD body in the local frame
  float vx = 0, vy = 0, vz = 0, rollspeed = 0, pitchspeed = 0, yawspeed = 0;
  float pose_covariance[21] = {};
  float velocity_covariance[21] = {};
  uint8_t frame_id = 1;        ///< MAV_FRAME_LOCAL_NED
  uint8_t child_frame_id = 12; ///< MAV_FRAME_BODY_FRD
  uint8_t reset_counter = 0;
  uint8_t estimator_type = 2;  ///< MAV_ESTIMATOR_TYPE_VISION
  int8_t quality = 0;          ///< 0..100, -1 failed
  std::vector<uint8_t> Pack() const;
  static Odometry Unpack(const std::vector<uint8_t>& p);
};

}  // namespace evp::flight::mavlink
