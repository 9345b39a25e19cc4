// MAVLink 2 framing, CRC, frame conversions, and interoperability with an independent
// implementation (node-mavlink, tools/mavlink-check): it decodes what we encode, we decode what
// it encodes, and the bridge does both over UDP with the bus on memq://.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "evp/common/time.h"
#include "evp/flight/mavlink.h"
#include "evp/flight/mavlink_bridge.h"
#include "evp/flight/mavlink_convert.h"

namespace evp::flight {
namespace {

using Fields = std::map<std::string, std::string>;

std::string CheckScript() {
  const char* src = std::getenv("EVP_SOURCE_DIR");
  return std::string(src ? src : ".") + "/tools/mavlink-check";
}

/// node-mavlink available? Fails (not skips) if node is there but the package was not
/// installed, so that CI notices.
bool NodeMavlinkReady() {
  if (std::system("node --version > /dev/null 2>&1") != 0) return false;
  std::ifstream pkg(CheckScript() + "/node_modules/node-mavlink/package.json");
  EXPECT_TRUE(pkg.good()) << "run 'npm install' in tools/mavlink-check";
  return pkg.good();
}

void WriteFile(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                              static_cast<std::streamsize>(bytes.size()));
}
std::vector<uint8_t> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

/// node check.js decode: one map per packet; the last map holds crc_errors and packets.
std::vector<Fields> NodeDecode(const std::vector<uint8_t>& bytes) {
  const std::string in = ::testing::TempDir() + "/mav_in.bin";
  const std::string out = ::testing::TempDir() + "/mav_out.txt";
  WriteFile(in, bytes);
  const std::string cmd = "node " + CheckScript() + "/check.js decode " + in + " > " + out;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::vector<Fields> rows;
  std::ifstream f(out);
  std::string line;
  while (std::getline(f, line)) {
    Fields row;
    std::istringstream s(line);
    std::string kv;
    while (s >> kv) {
      const auto eq = kv.find('=');
      if (eq != std::string::npos) row[kv.substr(0, eq)] = kv.substr(eq + 1);
    }
    rows.push_back(row);
  }
  return rows;
}

double D(const Fields& f, const std::string& k) {
  auto it = f.find(k);
  EXPECT_NE(it, f.end()) << "no field " << k;
  return it == f.end() ? std::nan("") : std::stod(it->second);
}
std::vector<double> Array(const Fields& f, const std::string& k) {
  std::vector<double> v;
  auto it = f.find(k);
  if (it == f.end()) return v;
  std::stringstream s(it->second);
  std::string x;
  while (std::getline(s, x, ',')) v.push_back(x == "NaN" ? std::nan("") : std::stod(x));
  return v;
}

TEST(Mavlink, CrcIsMcrf4xx) {
  const char* check = "123456789";
  EXPECT_EQ(mavlink::Crc16(reinterpret_cast<const uint8_t*>(check), 9), 0x6F91);
}

TEST(Mavlink, TruncationAndParserResync) {
  mavlink::VisionPositionEstimate v;
  v.usec = 42;
  v.x = 1;
  v.yaw = 0.5f;  // covariance and reset counter zero: truncated away
  const std::vector<uint8_t> f = mavlink::EncodeV2(7, 1, 197, mavlink::kVisionPositionEstimate, v.Pack());
  ASSERT_EQ(f[0], 0xFD);
  EXPECT_EQ(f[1], 32);  // payload length after truncation
  EXPECT_EQ(f.size(), 10u + 32u + 2u);
  std::vector<uint8_t> stream = {0x00, 0x13};  // garbage
  stream.insert(stream.end(), f.begin(), f.end());
  std::vector<uint8_t> bad = f;
  bad[15] ^= 0x40;  // corrupted payload
  stream.insert(stream.end(), bad.begin(), bad.end());
  stream.insert(stream.end(), f.begin(), f.end());
  mavlink::Parser p;
  std::vector<mavlink::Frame> frames;
  for (uint8_t b : stream) p.Feed(&b, 1, &frames);  // byte by byte
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_GE(p.crc_errors(), 1);
  EXPECT_EQ(frames[0].seq, 7);
  EXPECT_EQ(frames[0].compid, 197);
  // A datagram with a false start byte (length 253) before a frame: the frame is still found.
  std::vector<uint8_t> datagram = {0xFD, 0xFD};
  datagram.insert(datagram.end(), f.begin(), f.end());
  mavlink::Parser q;
  std::vector<mavlink::Frame> from_datagram;
  q.Feed(datagram.data(), datagram.size(), &from_datagram, true);
  EXPECT_EQ(from_datagram.size(), 1u);
  const mavlink::VisionPositionEstimate back = mavlink::VisionPositionEstimate::Unpack(frames[1].payload);
  EXPECT_EQ(back.usec, 42u);
  EXPECT_FLOAT_EQ(back.yaw, 0.5f);
  EXPECT_FLOAT_EQ(back.covariance[20], 0.0f);
}

VisionPose PoseOfBody(const Eigen::Vector3d& p_enu, const Eigen::Quaterniond& world_from_body) {
  VisionPose v;
  v.utime = 1000000;
  v.world_from_camera = world_from_body * BodyFromCameraRotation();
  v.camera_position_m = p_enu;  // camera at the body origin
  v.position_sigma_m = 0.1;
  v.reset_counter = 258;
  return v;
}

TEST(Mavlink, EnuFluToNedFrd) {
  // Level, heading north (ENU yaw +90 deg): NED yaw 0. Heading east: NED yaw +90 deg.
  NedPose n = BodyPoseNed(PoseOfBody(Eigen::Vector3d(1, 2, 3),
                                     FromEulerZyx(0, 0, M_PI / 2)), Eigen::Vector3d::Zero());
  EXPECT_NEAR((n.position_ned_m - Eigen::Vector3d(2, 1, -3)).norm(), 0, 1e-12);
  EXPECT_NEAR(n.yaw_rad, 0.0, 1e-9);
  n = BodyPoseNed(PoseOfBody(Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity()),
                  Eigen::Vector3d::Zero());
  EXPECT_NEAR(n.yaw_rad, M_PI / 2, 1e-9);
  EXPECT_NEAR(n.roll_rad, 0.0, 1e-9);
  // Nose up in FLU is a negative rotation about body y (left); in FRD pitch is positive.
  n = BodyPoseNed(PoseOfBody(Eigen::Vector3d::Zero(),
                             Eigen::Quaterniond(Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()))),
                  Eigen::Vector3d::Zero());
  EXPECT_NEAR(n.pitch_rad, 0.3, 1e-9);
  // Right side down in FLU is a positive rotation about x; in FRD roll is positive too.
  n = BodyPoseNed(PoseOfBody(Eigen::Vector3d::Zero(),
                             Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()))),
                  Eigen::Vector3d::Zero());
  EXPECT_NEAR(n.roll_rad, 0.2, 1e-9);
  // The camera offset is removed: camera 0.1 m forward of the body origin.
  VisionPose v = PoseOfBody(Eigen::Vector3d(0.1, 0, 5), Eigen::Quaterniond::Identity());
  n = BodyPoseNed(v, Eigen::Vector3d(0.1, 0, 0));
  EXPECT_NEAR((n.position_ned_m - Eigen::Vector3d(0, 0, -5)).norm(), 0, 1e-12);
}

TEST(Mavlink, NodeMavlinkDecodesWhatWeEncode) {
  if (!NodeMavlinkReady()) GTEST_SKIP() << "node is not installed";
  const VisionPose pose = PoseOfBody(Eigen::Vector3d(1, 2, 3), FromEulerZyx(0.05, -0.1, 0.7));
  const mavlink::VisionPositionEstimate vpe =
      MakeVisionPositionEstimate(pose, Eigen::Vector3d::Zero(), 0.02);
  const mavlink::Odometry odo = MakeOdometry(pose, Eigen::Vector3d::Zero(), 0.02);
  mavlink::Heartbeat hb;
  hb.type = 18;
  hb.autopilot = 8;
  mavlink::Attitude att;
  att.roll = 0.25f;
  att.time_boot_ms = 77;
  mavlink::GpsRawInt gps;
  gps.lat = 520000001;
  gps.fix_type = 3;
  gps.satellites_visible = 9;
  gps.alt_ellipsoid = 1234;
  mavlink::DistanceSensor ds;
  ds.current_distance = 321;
  ds.max_distance = 4000;
  mavlink::SysStatus ss;
  ss.voltage_battery = 16000;
  ss.battery_remaining = 50;
  mavlink::LocalPositionNed lp;
  lp.z = -4.5f;
  std::vector<uint8_t> bytes;
  uint8_t seq = 250;  // wraps around
  auto add = [&](uint32_t id, const std::vector<uint8_t>& payload) {
    const std::vector<uint8_t> f = mavlink::EncodeV2(seq++, 1, 197, id, payload);
    bytes.insert(bytes.end(), f.begin(), f.end());
  };
  add(mavlink::kHeartbeat, hb.Pack());
  add(mavlink::kVisionPositionEstimate, vpe.Pack());
  add(mavlink::kOdometry, odo.Pack());
  add(mavlink::kAttitude, att.Pack());
  add(mavlink::kGpsRawInt, gps.Pack());
  add(mavlink::kDistanceSensor, ds.Pack());
  add(mavlink::kSysStatus, ss.Pack());
  add(mavlink::kLocalPositionNed, lp.Pack());
  const std::vector<Fields> rows = NodeDecode(bytes);
  ASSERT_EQ(rows.size(), 9u);
  EXPECT_EQ(rows.back().at("crc_errors"), "0");
  EXPECT_EQ(rows.back().at("packets"), "8");
  const int msgids[] = {0, 102, 331, 30, 24, 132, 1, 32};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(D(rows[i], "msgid"), msgids[i]);
    EXPECT_EQ(D(rows[i], "seq"), (250 + i) % 256);
    EXPECT_EQ(D(rows[i], "sysid"), 1);
    EXPECT_EQ(D(rows[i], "compid"), 197);
  }
  EXPECT_EQ(D(rows[0], "type"), 18);
  const Fields& v = rows[1];
  EXPECT_EQ(D(v, "usec"), 1000000);
  EXPECT_NEAR(D(v, "x"), 2.0, 1e-6);
  EXPECT_NEAR(D(v, "y"), 1.0, 1e-6);
  EXPECT_NEAR(D(v, "z"), -3.0, 1e-6);
  EXPECT_NEAR(D(v, "yaw"), vpe.yaw, 1e-6);
  EXPECT_NEAR(D(v, "roll"), vpe.roll, 1e-6);
  EXPECT_NEAR(D(v, "pitch"), vpe.pitch, 1e-6);
  EXPECT_EQ(D(v, "resetCounter"), 2);  // 258 mod 256
  const std::vector<double> cov = Array(v, "covariance");
  ASSERT_EQ(cov.size(), 21u);
  EXPECT_NEAR(cov[0], 0.01, 1e-7);
  EXPECT_NEAR(cov[15], 0.0004, 1e-8);
  const Fields& o = rows[2];
  EXPECT_EQ(D(o, "frameId"), 1);
  EXPECT_EQ(D(o, "childFrameId"), 12);
  EXPECT_EQ(D(o, "estimatorType"), 2);
  const std::vector<double> q = Array(o, "q");
  ASSERT_EQ(q.size(), 4u);
  EXPECT_NEAR(q[0], odo.q[0], 1e-6);
  EXPECT_NEAR(q[3], odo.q[3], 1e-6);
  EXPECT_TRUE(std::isnan(D(o, "vx")));
  EXPECT_TRUE(std::isnan(Array(o, "velocityCovariance")[0]));
  EXPECT_NEAR(D(rows[3], "roll"), 0.25, 1e-7);
  EXPECT_EQ(D(rows[4], "lat"), 520000001);
  EXPECT_EQ(D(rows[4], "altEllipsoid"), 1234);
  EXPECT_EQ(D(rows[5], "currentDistance"), 321);
  EXPECT_EQ(D(rows[5], "orientation"), 25);
  EXPECT_EQ(D(rows[6], "voltageBattery"), 16000);
  EXPECT_EQ(D(rows[6], "batteryRemaining"), 50);
  EXPECT_NEAR(D(rows[7], "z"), -4.5, 1e-7);
}

/// A UDP socket on 127.0.0.1, ephemeral port.
struct Udp {
  Udp() {
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
    socklen_t len = sizeof(a);
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~Udp() { close(fd); }
  void SendTo(int to_port, const std::vector<uint8_t>& bytes) const {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<uint16_t>(to_port));
    sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  }
  /// Everything that arrives within `ms`.
  std::vector<uint8_t> ReceiveFor(int ms) const {
    std::vector<uint8_t> all;
    const int64_t end = MonotonicUs() + ms * 1000;
    while (MonotonicUs() < end) {
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 20) <= 0) continue;
      uint8_t buf[2048];
      const ssize_t n = recv(fd, buf, sizeof(buf), 0);
      if (n > 0) all.insert(all.end(), buf, buf + n);
    }
    return all;
  }
  int fd;
  int port;
};

TEST(Mavlink, BridgeOverUdpAgainstNodeMavlink) {
  if (!NodeMavlinkReady()) GTEST_SKIP() << "node is not installed";
  // The autopilot's messages, encoded by node-mavlink.
  const std::string ap_file = ::testing::TempDir() + "/autopilot.bin";
  ASSERT_EQ(std::system(("node " + CheckScript() + "/check.js encode " + ap_file + " > /dev/null").c_str()), 0);
  const std::vector<uint8_t> autopilot_bytes = ReadFile(ap_file);
  ASSERT_GT(autopilot_bytes.size(), 100u);

  transport::TransportOptions t;
  t.lcm_url = "memq://";
  transport::Bus bus(t);
  std::mutex mutex;
  std::vector<evp::telemetry_t> telemetry;
  bus.Subscribe<evp::telemetry_t>(channels::kTelemetry, [&](const evp::telemetry_t& m, const transport::RxInfo&) {
    std::lock_guard<std::mutex> l(mutex);
    telemetry.push_back(m);
  });
  Udp autopilot;
  MavlinkBridgeOptions o;
  o.local_host = "127.0.0.1";
  o.local_port = 0;
  o.remote_port = autopilot.port;
  o.output = "both";
  MavlinkBridge bridge(o, &bus);
  StopToken stop;
  std::thread runner([&] { bridge.Run(stop); });

  autopilot.SendTo(bridge.local_port(), autopilot_bytes);
  std::vector<uint8_t> noise = {0xFD, 0x05, 0x00, 0x01};  // a broken frame
  autopilot.SendTo(bridge.local_port(), noise);
  // Poses: two good ones (apart, the rate limit is 50 Hz), one up to scale (not forwarded).
  evp::pose_t p{};
  p.header.frame_id = "world";
  p.frame_convention = evp::pose_t::FRAME_WORLD_METRIC;
  p.tracking_state = evp::pose_t::STATE_OK;
  const Eigen::Quaterniond wc = FromEulerZyx(0, 0, 0.3) * BodyFromCameraRotation();
  p.orientation_wxyz[0] = wc.w();
  p.orientation_wxyz[1] = wc.x();
  p.orientation_wxyz[2] = wc.y();
  p.orientation_wxyz[3] = wc.z();
  p.position_m[0] = 4;
  p.position_m[1] = 5;
  p.position_m[2] = 6;
  p.position_sigma_m = 0.05f;
  p.orientation_sigma_rad = 0.01f;
  p.reset_counter = 3;
  p.header.utime = WallTimeUs();
  bus.Publish(channels::kPose, p);
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  p.header.seq = 1;
  p.header.utime = WallTimeUs();
  p.position_m[0] = 4.5;
  bus.Publish(channels::kPose, p);
  p.header.seq = 2;
  p.frame_convention = evp::pose_t::FRAME_FIRST_CAMERA_UP_TO_SCALE;
  bus.Publish(channels::kPose, p);
  const std::vector<uint8_t> out = autopilot.ReceiveFor(1200);
  stop.RequestStop();
  runner.join();

  // What the bridge sent, decoded by node-mavlink.
  const std::vector<Fields> rows = NodeDecode(out);
  ASSERT_GE(rows.size(), 2u);
  EXPECT_EQ(rows.back().at("crc_errors"), "0");
  std::vector<const Fields*> vpe, odo, hb;
  int last_seq = -1;
  for (std::size_t i = 0; i + 1 < rows.size(); ++i) {
    const int seq = static_cast<int>(D(rows[i], "seq"));
    if (last_seq >= 0) EXPECT_EQ(seq, (last_seq + 1) % 256) << "sequence numbers increase by one";
    last_seq = seq;
    const int id = static_cast<int>(D(rows[i], "msgid"));
    if (id == 102) vpe.push_back(&rows[i]);
    if (id == 331) odo.push_back(&rows[i]);
    if (id == 0) hb.push_back(&rows[i]);
  }
  ASSERT_EQ(vpe.size(), 2u);
  ASSERT_EQ(odo.size(), 2u);
  EXPECT_GE(hb.size(), 1u);
  EXPECT_EQ(D(*hb[0], "type"), 18);  // MAV_TYPE_ONBOARD_CONTROLLER
  EXPECT_NEAR(D(*vpe[0], "x"), 5.0, 1e-6);   // north = ENU y
  EXPECT_NEAR(D(*vpe[0], "y"), 4.0, 1e-6);   // east = ENU x
  EXPECT_NEAR(D(*vpe[1], "y"), 4.5, 1e-6);
  EXPECT_NEAR(D(*vpe[0], "z"), -6.0, 1e-6);
  EXPECT_NEAR(D(*vpe[0], "yaw"), M_PI / 2 - 0.3, 1e-6);  // ENU yaw 0.3 from east
  EXPECT_EQ(D(*vpe[0], "resetCounter"), 3);
  EXPECT_NEAR(Array(*vpe[0], "covariance")[0], 0.0025, 1e-7);
  EXPECT_NEAR(Array(*vpe[0], "covariance")[20], 0.0001, 1e-8);
  EXPECT_EQ(D(*odo[0], "resetCounter"), 3);
  EXPECT_EQ(bridge.counters().Get("poses.not_metric"), 1);

  // What the autopilot said, as TELEMETRY.
  std::lock_guard<std::mutex> l(mutex);
  ASSERT_GT(telemetry.size(), 20u);  // 50 Hz while the autopilot is heard
  const evp::telemetry_t& tm = telemetry.back();
  const Eigen::Quaterniond enu_flu(tm.attitude_wxyz[0], tm.attitude_wxyz[1], tm.attitude_wxyz[2],
                                   tm.attitude_wxyz[3]);
  const Eigen::Vector3d euler_ned = EulerZyx(EnuFluToNedFrd(enu_flu));
  EXPECT_NEAR(euler_ned.x(), 0.1, 1e-6);
  EXPECT_NEAR(euler_ned.y(), -0.2, 1e-6);
  EXPECT_NEAR(euler_ned.z(), 1.2, 1e-6);
  EXPECT_NEAR(tm.gyro_rad_s[0], 0.01, 1e-7);
  EXPECT_NEAR(tm.gyro_rad_s[1], -0.02, 1e-7);
  EXPECT_NEAR(tm.gyro_rad_s[2], 0.03, 1e-7);
  EXPECT_NEAR(tm.baro_altitude_m, 7.25, 1e-6);
  EXPECT_TRUE(tm.range_valid);
  EXPECT_NEAR(tm.range_m, 7.25, 1e-9);
  EXPECT_EQ(tm.gps_fix, evp::telemetry_t::GPS_3D);
  EXPECT_EQ(tm.gps_satellites, 14);
  EXPECT_NEAR(tm.gps_lat_deg, 52.0, 1e-9);
  EXPECT_NEAR(tm.gps_lon_deg, 5.0, 1e-9);
  EXPECT_NEAR(tm.gps_alt_m, 57.0, 1e-9);
  EXPECT_NEAR(tm.battery_v, 15.65, 1e-9);
  EXPECT_NEAR(tm.battery_remaining, 0.73, 1e-6);
  EXPECT_EQ(tm.mission_state, evp::telemetry_t::MISSION_FLYING);  // armed
  EXPECT_EQ(tm.poses_received, 3);
  EXPECT_EQ(tm.poses_rejected, 1);
  EXPECT_GE(bridge.counters().Get("mavlink.rx.ok"), 6);
}

TEST(Mavlink, BridgeOverASerialLine) {
  if (!NodeMavlinkReady()) GTEST_SKIP() << "node is not installed";
  const std::string ap_file = ::testing::TempDir() + "/autopilot_serial.bin";
  ASSERT_EQ(std::system(("node " + CheckScript() + "/check.js encode " + ap_file + " > /dev/null").c_str()), 0);
  const std::vector<uint8_t> autopilot_bytes = ReadFile(ap_file);
  // A pseudo-terminal stands in for the autopilot's serial port.
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const std::string slave = ptsname(master);

  transport::TransportOptions t;
  t.lcm_url = "memq://";
  transport::Bus bus(t);
  std::mutex mutex;
  std::vector<evp::telemetry_t> telemetry;
  bus.Subscribe<evp::telemetry_t>(channels::kTelemetry, [&](const evp::telemetry_t& m, const transport::RxInfo&) {
    std::lock_guard<std::mutex> l(mutex);
    telemetry.push_back(m);
  });
  MavlinkBridgeOptions o;
  o.serial_device = slave;
  o.serial_baud = 115200;
  MavlinkBridge bridge(o, &bus);
  StopToken stop;
  std::thread runner([&] { bridge.Run(stop); });
  // The autopilot's bytes in small pieces, as a serial line delivers them.
  for (std::size_t i = 0; i < autopilot_bytes.size(); i += 7) {
    const std::size_t n = std::min<std::size_t>(7, autopilot_bytes.size() - i);
    ASSERT_EQ(write(master, autopilot_bytes.data() + i, n), static_cast<ssize_t>(n));
  }
  evp::pose_t p{};
  p.header.utime = WallTimeUs();
  p.header.frame_id = "world";
  p.frame_convention = evp::pose_t::FRAME_WORLD_METRIC;
  p.tracking_state = evp::pose_t::STATE_OK;
  const Eigen::Quaterniond wc = BodyFromCameraRotation();
  p.orientation_wxyz[0] = wc.w();
  p.orientation_wxyz[1] = wc.x();
  p.orientation_wxyz[2] = wc.y();
  p.orientation_wxyz[3] = wc.z();
  p.position_m[0] = 1;
  p.position_sigma_m = -1;  // unknown: covariance[0] NaN
  bus.Publish(channels::kPose, p);
  std::vector<uint8_t> out;
  const int64_t end = MonotonicUs() + 1200000;
  while (MonotonicUs() < end) {
    pollfd pf{master, POLLIN, 0};
    if (poll(&pf, 1, 20) <= 0) continue;
    uint8_t buf[1024];
    const ssize_t n = read(master, buf, sizeof(buf));
    if (n > 0) out.insert(out.end(), buf, buf + n);
  }
  stop.RequestStop();
  runner.join();
  close(master);
  const std::vector<Fields> rows = NodeDecode(out);
  ASSERT_GE(rows.size(), 3u);
  EXPECT_EQ(rows.back().at("crc_errors"), "0");
  bool saw_vpe = false;
  for (const Fields& r : rows) {
    if (r.count("msgid") && r.at("msgid") == "102") {
      saw_vpe = true;
      EXPECT_NEAR(D(r, "y"), 1.0, 1e-6);  // east
      EXPECT_TRUE(std::isnan(Array(r, "covariance")[0]));
    }
  }
  EXPECT_TRUE(saw_vpe);
  std::lock_guard<std::mutex> l(mutex);
  ASSERT_FALSE(telemetry.empty());
  EXPECT_NEAR(telemetry.back().range_m, 7.25, 1e-9);
  EXPECT_EQ(bridge.counters().Get("mavlink.rx.ok"), 6);
}

}  // namespace
}  // namespace evp::flight
