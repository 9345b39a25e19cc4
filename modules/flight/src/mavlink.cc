#include "evp/flight/mavlink.h"

#include <cstring>

namespace evp::flight::mavlink {

namespace {
constexpr uint8_t kStxV2 = 0xFD;
constexpr uint8_t kStxV1 = 0xFE;
constexpr uint8_t kHeaderV2 = 10;  // STX len incompat compat seq sys comp msgid(3)
constexpr uint8_t kHeaderV1 = 6;   // STX len seq sys comp msgid
constexpr uint8_t kSignatureBytes = 13;
constexpr uint8_t kIncompatSigned = 0x01;

// id, name, CRC_EXTRA, payload length without / with extensions (common.xml).
constexpr MessageInfo kMessages[] = {
    {kHeartbeat, "HEARTBEAT", 50, 9, 9},
    {kSysStatus, "SYS_STATUS", 124, 31, 43},
    {kGpsRawInt, "GPS_RAW_INT", 24, 30, 52},
    {kAttitude, "ATTITUDE", 39, 28, 28},
    {kLocalPositionNed, "LOCAL_POSITION_NED", 185, 28, 28},
    {kVisionPositionEstimate, "VISION_POSITION_ESTIMATE", 158, 32, 117},
    {kDistanceSensor, "DISTANCE_SENSOR", 85, 14, 39},
    {kOdometry, "ODOMETRY", 91, 230, 233},
};
}  // namespace

uint16_t CrcAccumulate(uint8_t byte, uint16_t crc) {
  uint8_t tmp = byte ^ static_cast<uint8_t>(crc & 0xFF);
  tmp ^= static_cast<uint8_t>(tmp << 4);
  return static_cast<uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

uint16_t Crc16(const uint8_t* data, std::size_t n, uint16_t crc) {
  for (std::size_t i = 0; i < n; ++i) crc = CrcAccumulate(data[i], crc);
  return crc;
}

const MessageInfo* FindMessage(uint32_t id) {
  for (const MessageInfo& m : kMessages) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

std::vector<uint8_t> EncodeV2(uint8_t seq, uint8_t sysid, uint8_t compid, uint32_t msgid,
                              std::vector<uint8_t> payload) {
  const MessageInfo* info = FindMessage(msgid);
  payload.resize(info ? info->max_length : payload.size(), 0);
  while (payload.size() > 1 && payload.back() == 0) payload.pop_back();
  std::vector<uint8_t> f;
  f.reserve(kHeaderV2 + payload.size() + 2);
  f.push_back(kStxV2);
  f.push_back(static_cast<uint8_t>(payload.size()));
  f.push_back(0);  // incompat flags: unsigned
  f.push_back(0);  // compat flags
  f.push_back(seq);
  f.push_back(sysid);
  f.push_back(compid);
  f.push_back(static_cast<uint8_t>(msgid & 0xFF));
  f.push_back(static_cast<uint8_t>((msgid >> 8) & 0xFF));
  f.push_back(static_cast<uint8_t>((msgid >> 16) & 0xFF));
  f.insert(f.end(), payload.begin(), payload.end());
  uint16_t crc = Crc16(f.data() + 1, f.size() - 1);
  crc = CrcAccumulate(info ? info->crc_extra : 0, crc);
  f.push_back(static_cast<uint8_t>(crc & 0xFF));
  f.push_back(static_cast<uint8_t>(crc >> 8));
  return f;
}

void Parser::Feed(const uint8_t* data, std::size_t n, std::vector<Frame>* out,
                  bool end_of_datagram) {
  buf_.insert(buf_.end(), data, data + n);
  std::size_t at = 0;
  while (true) {
    if (ScanOne(&at, out)) continue;
    // The candidate at `at` needs more bytes. A stream waits for them; the rest of a datagram
    // never comes, so drop this start byte and scan on.
    if (!end_of_datagram || at >= buf_.size()) break;
    ++at;
    ++skipped_;
  }
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(std::min(at, buf_.size())));
  if (buf_.size() > 4096) {  // garbage without any frame: drop it
    skipped_ += static_cast<int64_t>(buf_.size());
    buf_.clear();
  }
}

bool Parser::ScanOne(std::size_t* at_io, std::vector<Frame>* out) {
  std::size_t& at = *at_io;
  {
    // Find a start byte.
    while (at < buf_.size() && buf_[at] != kStxV2 && buf_[at] != kStxV1) {
      ++at;
      ++skipped_;
    }
    if (at + 2 > buf_.size()) return false;
    const bool v2 = buf_[at] == kStxV2;
    const std::size_t len = buf_[at + 1];
    const std::size_t header = v2 ? kHeaderV2 : kHeaderV1;
    if (at + header > buf_.size()) return false;
    const bool is_signed = v2 && (buf_[at + 2] & kIncompatSigned);
    const std::size_t total = header + len + 2 + (is_signed ? kSignatureBytes : 0);
    if (at + total > buf_.size()) return false;
    const uint8_t* f = buf_.data() + at;
    Frame fr;
    fr.version = v2 ? 2 : 1;
    fr.signed_frame = is_signed;
    if (v2) {
      fr.seq = f[4];
      fr.sysid = f[5];
      fr.compid = f[6];
      fr.msgid = f[7] | (f[8] << 8) | (static_cast<uint32_t>(f[9]) << 16);
    } else {
      fr.seq = f[2];
      fr.sysid = f[3];
      fr.compid = f[4];
      fr.msgid = f[5];
    }
    const MessageInfo* info = FindMessage(fr.msgid);
    if (!info) {
      // Without CRC_EXTRA the frame cannot be checked: skip it whole if it looks complete,
      // else only its start byte.
      ++unknown_;
      at += total;
      return true;
    }
    uint16_t crc = Crc16(f + 1, header - 1 + len);
    crc = CrcAccumulate(info->crc_extra, crc);
    const uint16_t got = f[header + len] | (f[header + len + 1] << 8);
    if (crc != got || len > info->max_length) {
      ++crc_errors_;
      ++at;  // resynchronise on the next start byte
      ++skipped_;
      return true;
    }
    fr.payload.assign(f + header, f + header + len);
    out->push_back(std::move(fr));
    at += total;
    return true;
  }
}

template <class T>
Writer& Writer::Put(T value) {
  uint8_t b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));  // little-endian host assumed (x86, ARM)
  bytes.insert(bytes.end(), b, b + sizeof(T));
  return *this;
}

template <class T>
T Reader::Get() {
  uint8_t b[sizeof(T)] = {};
  for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = at_ + i < p_.size() ? p_[at_ + i] : 0;
  at_ += sizeof(T);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template Writer& Writer::Put(uint8_t);
template Writer& Writer::Put(int8_t);
template Writer& Writer::Put(uint16_t);
template Writer& Writer::Put(int16_t);
template Writer& Writer::Put(uint32_t);
template Writer& Writer::Put(int32_t);
template Writer& Writer::Put(uint64_t);
template Writer& Writer::Put(float);
template uint8_t Reader::Get();
template int8_t Reader::Get();
template uint16_t Reader::Get();
template int16_t Reader::Get();
template uint32_t Reader::Get();
template int32_t Reader::Get();
template uint64_t Reader::Get();
template float Reader::Get();

std::vector<uint8_t> Heartbeat::Pack() const {
  Writer w;
  w.Put(custom_mode).Put(type).Put(autopilot).Put(base_mode).Put(system_status).Put(mavlink_version);
  return w.bytes;
}
Heartbeat Heartbeat::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  Heartbeat m;
  m.custom_mode = r.Get<uint32_t>();
  m.type = r.Get<uint8_t>();
  m.autopilot = r.Get<uint8_t>();
  m.base_mode = r.Get<uint8_t>();
  m.system_status = r.Get<uint8_t>();
  m.mavlink_version = r.Get<uint8_t>();
  return m;
}

std::vector<uint8_t> SysStatus::Pack() const {
  Writer w;
  w.Put(sensors_present).Put(sensors_enabled).Put(sensors_health).Put(load).Put(voltage_battery);
  w.Put(current_battery).Put(drop_rate_comm).Put(errors_comm);
  for (uint16_t e : errors_count) w.Put(e);
  w.Put(battery_remaining);
  return w.bytes;
}
SysStatus SysStatus::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  SysStatus m;
  m.sensors_present = r.Get<uint32_t>();
  m.sensors_enabled = r.Get<uint32_t>();
  m.sensors_health = r.Get<uint32_t>();
  m.load = r.Get<uint16_t>();
  m.voltage_battery = r.Get<uint16_t>();
  m.current_battery = r.Get<int16_t>();
  m.drop_rate_comm = r.Get<uint16_t>();
  m.errors_comm = r.Get<uint16_t>();
  for (uint16_t& e : m.errors_count) e = r.Get<uint16_t>();
  m.battery_remaining = r.Get<int8_t>();
  return m;
}

std::vector<uint8_t> GpsRawInt::Pack() const {
  Writer w;
  w.Put(time_usec).Put(lat).Put(lon).Put(alt).Put(eph).Put(epv).Put(vel).Put(cog);
  w.Put(fix_type).Put(satellites_visible);
  w.Put(alt_ellipsoid).Put(uint32_t{0}).Put(uint32_t{0}).Put(uint32_t{0}).Put(uint32_t{0});
  w.Put(uint16_t{0});  // yaw (unknown)
  return w.bytes;
}
GpsRawInt GpsRawInt::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  GpsRawInt m;
  m.time_usec = r.Get<uint64_t>();
  m.lat = r.Get<int32_t>();
  m.lon = r.Get<int32_t>();
  m.alt = r.Get<int32_t>();
  m.eph = r.Get<uint16_t>();
  m.epv = r.Get<uint16_t>();
  m.vel = r.Get<uint16_t>();
  m.cog = r.Get<uint16_t>();
  m.fix_type = r.Get<uint8_t>();
  m.satellites_visible = r.Get<uint8_t>();
  m.alt_ellipsoid = r.Get<int32_t>();
  return m;
}

std::vector<uint8_t> Attitude::Pack() const {
  Writer w;
  w.Put(time_boot_ms).Put(roll).Put(pitch).Put(yaw).Put(rollspeed).Put(pitchspeed).Put(yawspeed);
  return w.bytes;
}
Attitude Attitude::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  Attitude m;
  m.time_boot_ms = r.Get<uint32_t>();
  m.roll = r.Get<float>();
  m.pitch = r.Get<float>();
  m.yaw = r.Get<float>();
  m.rollspeed = r.Get<float>();
  m.pitchspeed = r.Get<float>();
  m.yawspeed = r.Get<float>();
  return m;
}

std::vector<uint8_t> LocalPositionNed::Pack() const {
  Writer w;
  w.Put(time_boot_ms).Put(x).Put(y).Put(z).Put(vx).Put(vy).Put(vz);
  return w.bytes;
}
LocalPositionNed LocalPositionNed::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  LocalPositionNed m;
  m.time_boot_ms = r.Get<uint32_t>();
  m.x = r.Get<float>();
  m.y = r.Get<float>();
  m.z = r.Get<float>();
  m.vx = r.Get<float>();
  m.vy = r.Get<float>();
  m.vz = r.Get<float>();
  return m;
}

std::vector<uint8_t> VisionPositionEstimate::Pack() const {
  Writer w;
  w.Put(usec).Put(x).Put(y).Put(z).Put(roll).Put(pitch).Put(yaw);
  for (float c : covariance) w.Put(c);
  w.Put(reset_counter);
  return w.bytes;
}
VisionPositionEstimate VisionPositionEstimate::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  VisionPositionEstimate m;
  m.usec = r.Get<uint64_t>();
  m.x = r.Get<float>();
  m.y = r.Get<float>();
  m.z = r.Get<float>();
  m.roll = r.Get<float>();
  m.pitch = r.Get<float>();
  m.yaw = r.Get<float>();
  for (float& c : m.covariance) c = r.Get<float>();
  m.reset_counter = r.Get<uint8_t>();
  return m;
}

std::vector<uint8_t> DistanceSensor::Pack() const {
  Writer w;
  w.Put(time_boot_ms).Put(min_distance).Put(max_distance).Put(current_distance);
  w.Put(type).Put(id).Put(orientation).Put(covariance);
  return w.bytes;
}
DistanceSensor DistanceSensor::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  DistanceSensor m;
  m.time_boot_ms = r.Get<uint32_t>();
  m.min_distance = r.Get<uint16_t>();
  m.max_distance = r.Get<uint16_t>();
  m.current_distance = r.Get<uint16_t>();
  m.type = r.Get<uint8_t>();
  m.id = r.Get<uint8_t>();
  m.orientation = r.Get<uint8_t>();
  m.covariance = r.Get<uint8_t>();
  return m;
}

std::vector<uint8_t> Odometry::Pack() const {
  Writer w;
  w.Put(time_usec).Put(x).Put(y).Put(z);
  for (float v : q) w.Put(v);
  w.Put(vx).Put(vy).Put(vz).Put(rollspeed).Put(pitchspeed).Put(yawspeed);
  for (float c : pose_covariance) w.Put(c);
  for (float c : velocity_covariance) w.Put(c);
  w.Put(frame_id).Put(child_frame_id).Put(reset_counter).Put(estimator_type).Put(quality);
  return w.bytes;
}
Odometry Odometry::Unpack(const std::vector<uint8_t>& p) {
  Reader r(p);
  Odometry m;
  m.time_usec = r.Get<uint64_t>();
  m.x = r.Get<float>();
  m.y = r.Get<float>();
  m.z = r.Get<float>();
  for (float& v : m.q) v = r.Get<float>();
  m.vx = r.Get<float>();
  m.vy = r.Get<float>();
  m.vz = r.Get<float>();
  m.rollspeed = r.Get<float>();
  m.pitchspeed = r.Get<float>();
  m.yawspeed = r.Get<float>();
  for (float& c : m.pose_covariance) c = r.Get<float>();
  for (float& c : m.velocity_covariance) c = r.Get<float>();
  m.frame_id = r.Get<uint8_t>();
  m.child_frame_id = r.Get<uint8_t>();
  m.reset_counter = r.Get<uint8_t>();
  m.estimator_type = r.Get<uint8_t>();
  m.quality = r.Get<int8_t>();
  return m;
}

}  // namespace evp::flight::mavlink
