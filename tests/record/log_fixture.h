#pragma once
// Test helpers: LCM logs written with lcm::LogFile, with known contents.

#include <lcm/lcm-cpp.hpp>

#include <map>
#include <string>
#include <vector>

#include "evp/image_t.hpp"
#include "evp/mission_cmd_t.hpp"
#include "evp/node_status_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::test {

template <class T>
void WriteMessage(lcm::LogFile* log, const std::string& channel, const T& msg, int64_t utime) {
  std::vector<uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  lcm::LogEvent e;
  e.eventnum = 0;  // the writer numbers events itself
  e.timestamp = utime;
  e.channel = channel;
  e.datalen = static_cast<int32_t>(buf.size());
  e.data = buf.data();
  log->writeEvent(&e);
}

inline evp::image_t MakeImageMsg(int64_t seq, int64_t utime, int bytes = 3000) {
  evp::image_t m{};
  m.header.seq = seq;
  m.header.utime = utime;
  m.header.frame_id = "camera";
  m.width = 640;
  m.height = 380;
  m.pixel_format = evp::image_t::PIXEL_GRAY8;
  m.compression = evp::image_t::COMPRESSION_JPEG;
  m.data.resize(static_cast<std::size_t>(bytes));
  for (std::size_t i = 0; i < m.data.size(); ++i) m.data[i] = static_cast<uint8_t>((i * 7 + seq) & 0xff);
  m.size = bytes;
  return m;
}

inline evp::pose_t MakePoseMsg(int64_t seq, int64_t utime) {
  evp::pose_t p{};
  p.header.seq = seq;
  p.header.utime = utime;
  p.header.frame_id = "world";
  p.image_seq = seq;
  p.position_m[0] = 0.5 * static_cast<double>(seq);
  p.position_m[1] = -1.0;
  p.position_m[2] = 10.0;
  p.orientation_wxyz[0] = 1.0;
  p.tracking_state = evp::pose_t::STATE_OK;
  p.tracked_features = 150;
  return p;
}

/// What a fixture log holds: events per channel in order of writing.
struct FixtureLog {
  std::map<std::string, int> per_table;  // expected rows per table
  int unknown = 0;                       // events of unknown type
  int total = 0;
};

/// Writes a log with images (IMAGE and IMAGE/d2), poses, telemetry, mission commands, node
/// status and some events of an unknown type.
inline FixtureLog WriteFixtureLog(const std::string& path, int images = 40) {
  lcm::LogFile log(path, "w");
  FixtureLog f;
  const int64_t t0 = 1700000000000000;
  for (int i = 0; i < images; ++i) {
    const int64_t t = t0 + i * 33333;
    WriteMessage(&log, "IMAGE", MakeImageMsg(i, t, 2000 + 37 * i), t + 500);
    ++f.per_table["image"];
    if (i % 2 == 0) {
      WriteMessage(&log, "POSE", MakePoseMsg(i / 2, t), t + 9000);
      ++f.per_table["pose"];
    }
    if (i % 4 == 0) {
      evp::telemetry_t tm{};
      tm.header.seq = i / 4;
      tm.header.utime = t;
      tm.attitude_wxyz[0] = 1;
      tm.baro_altitude_m = 12.5;
      tm.num_acks = 1;
      tm.acks.resize(1);
      tm.acks[0].command_id = 7;
      tm.acks[0].accepted = true;
      tm.acks[0].reason = "";
      WriteMessage(&log, "TELEMETRY", tm, t + 100);
      ++f.per_table["telemetry"];
    }
    if (i % 10 == 5) {
      WriteMessage(&log, "IMAGE/d2", MakeImageMsg(i, t, 1500), t + 700);
      ++f.per_table["image"];
      std::vector<uint8_t> junk(64, static_cast<uint8_t>(i));
      lcm::LogEvent e;
      e.timestamp = t;
      e.channel = "SOMETHING_ELSE";
      e.datalen = static_cast<int32_t>(junk.size());
      e.data = junk.data();
      log.writeEvent(&e);
      ++f.unknown;
    }
  }
  evp::mission_cmd_t cmd{};
  cmd.header.utime = t0 + 1000;
  cmd.command_id = 3;
  cmd.type = evp::mission_cmd_t::TYPE_CONFIGURE;
  cmd.map_path = "/maps/field.evpmap";  // a LOAD_MAP's field, exported as any other
  cmd.has_camera = true;
  cmd.camera.width = 320;
  cmd.camera.height = 190;
  cmd.camera.fps = 15;
  cmd.mission.num_waypoints = 2;
  cmd.mission.waypoints.resize(2);
  cmd.mission.waypoints[1].position_m[0] = 4.0;
  cmd.mission.data_folder = "logs/x";
  WriteMessage(&log, "MISSION_CMD", cmd, t0 + 1000);
  ++f.per_table["mission_cmd"];
  evp::node_status_t st{};
  st.header.utime = t0 + 2000;
  st.node = "evp-camera";
  st.num_counters = 1;
  st.counters.resize(1);
  st.counters[0].name = "tx.IMAGE.ok";
  st.counters[0].value = 40;
  WriteMessage(&log, "STATUS", st, t0 + 2000);
  ++f.per_table["node_status"];
  for (const auto& kv : f.per_table) f.total += kv.second;
  f.total += f.unknown;
  return f;
}

}  // namespace evp::test
