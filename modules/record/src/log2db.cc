// LCM log -> SQLite: one table per message type, columns from the decoded fields.
#include "evp/record/log2db.h"

#include <sqlite3.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <variant>

#include "evp/body_state_t.hpp"
#include "evp/image_t.hpp"
#include "evp/mission_cmd_t.hpp"
#include "evp/node_status_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/slam_map_t.hpp"
#include "evp/slam_status_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::record {

namespace {

struct Null {};
using Value = std::variant<Null, int64_t, double, std::string, std::vector<uint8_t>>;

/// The columns of one row, in order; the first row of a type defines its table.
class Row {
 public:
  void Int(const std::string& n, int64_t v) { Add(n, "INTEGER", v); }
  void Real(const std::string& n, double v) {
    Add(n, "REAL", std::isfinite(v) ? Value(v) : Value(Null{}));  // SQLite has no NaN
  }
  void Text(const std::string& n, const std::string& v) { Add(n, "TEXT", v); }
  void Blob(const std::string& n, const std::vector<uint8_t>* v) {
    Add(n, "BLOB", v ? Value(*v) : Value(Null{}));  // a copy: the message is gone when the row is written
  }
  template <std::size_t N, class T>
  void Reals(const std::string& n, const T (&a)[N]) {
    for (std::size_t i = 0; i < N; ++i) Real(n + "_" + std::to_string(i), a[i]);
  }
  void Header(const evp::header_t& h) {
    Int("seq", h.seq);
    Int("utime", h.utime);
    Text("frame_id", h.frame_id);
  }
  struct Column {
    std::string name, type;
    Value value;
  };
  std::vector<Column> columns;

 private:
  void Add(const std::string& n, const char* type, Value v) { columns.push_back({n, type, std::move(v)}); }
};

// Minimal JSON for variable-length parts.
std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      out += b;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}
std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream ss;
  ss.precision(17);
  ss << v;
  return ss.str();
}
template <class T, class F>
std::string JsonList(const std::vector<T>& items, F one) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + one(items[i]);
  return out + "]";
}
std::string AcksJson(const std::vector<evp::cmd_ack_t>& acks) {
  return JsonList(acks, [](const evp::cmd_ack_t& a) {
    return "{\"command_id\":" + std::to_string(a.command_id) +
           ",\"accepted\":" + (a.accepted ? "true" : "false") + ",\"reason\":" + JsonString(a.reason) + "}";
  });
}

void Columns(const evp::image_t& m, Row& r, const Log2DbOptions& o) {
  r.Header(m.header);
  r.Int("width", m.width);
  r.Int("height", m.height);
  r.Int("row_stride", m.row_stride);
  r.Int("pixel_format", m.pixel_format);
  r.Int("compression", m.compression);
  r.Int("exposure_us", m.exposure_us);
  r.Int("size", m.size);
  r.Blob("data", o.with_images ? &m.data : nullptr);
}

void Columns(const evp::pose_t& m, Row& r, const Log2DbOptions&) {
  r.Header(m.header);
  r.Int("image_seq", m.image_seq);
  r.Int("frame_convention", m.frame_convention);
  r.Reals("position_m", m.position_m);
  r.Reals("orientation_wxyz", m.orientation_wxyz);
  r.Real("position_sigma_m", m.position_sigma_m);
  r.Real("orientation_sigma_rad", m.orientation_sigma_rad);
  r.Int("tracking_state", m.tracking_state);
  r.Int("reset_counter", m.reset_counter);
  r.Int("tracked_features", m.tracked_features);
  r.Real("processing_ms", m.processing_ms);
}

void Columns(const evp::telemetry_t& m, Row& r, const Log2DbOptions&) {
  r.Header(m.header);
  r.Reals("accel_m_s2", m.accel_m_s2);
  r.Reals("gyro_rad_s", m.gyro_rad_s);
  r.Reals("attitude_wxyz", m.attitude_wxyz);
  r.Real("baro_altitude_m", m.baro_altitude_m);
  r.Int("range_valid", m.range_valid);
  r.Real("range_m", m.range_m);
  r.Int("gps_fix", m.gps_fix);
  r.Int("gps_satellites", m.gps_satellites);
  r.Real("gps_lat_deg", m.gps_lat_deg);
  r.Real("gps_lon_deg", m.gps_lon_deg);
  r.Real("gps_alt_m", m.gps_alt_m);
  r.Reals("gps_position_m", m.gps_position_m);
  r.Real("battery_v", m.battery_v);
  r.Real("battery_remaining", m.battery_remaining);
  r.Int("mission_state", m.mission_state);
  r.Int("position_source", m.position_source);
  r.Int("estimation_enabled", m.estimation_enabled);
  r.Real("pose_age_s", m.pose_age_s);
  r.Int("images_sent", m.images_sent);
  r.Int("poses_received", m.poses_received);
  r.Int("poses_rejected", m.poses_rejected);
  r.Int("num_acks", m.num_acks);
  r.Text("acks", AcksJson(m.acks));
}

void Columns(const evp::mission_cmd_t& m, Row& r, const Log2DbOptions&) {
  r.Header(m.header);
  r.Int("command_id", m.command_id);
  r.Int("type", m.type);
  r.Int("has_camera", m.has_camera);
  const evp::camera_config_t& c = m.camera;
  r.Int("camera_width", c.width);
  r.Int("camera_height", c.height);
  for (auto [n, v] : {std::pair<const char*, double>{"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx},
                      {"cy", c.cy}, {"k1", c.k1}, {"k2", c.k2}, {"k3", c.k3}, {"p1", c.p1},
                      {"p2", c.p2}, {"fps", c.fps}}) {
    r.Real(std::string("camera_") + n, v);
  }
  r.Int("camera_colour_space", c.colour_space);
  r.Int("camera_compression", c.compression);
  r.Int("camera_jpeg_quality", c.jpeg_quality);
  r.Int("has_slam", m.has_slam);
  const evp::slam_config_t& s = m.slam;
  r.Int("slam_num_features", s.num_features);
  r.Int("slam_pyramid_levels", s.pyramid_levels);
  r.Real("slam_scale_factor", s.scale_factor);
  r.Int("slam_fast_threshold_initial", s.fast_threshold_initial);
  r.Int("slam_fast_threshold_min", s.fast_threshold_min);
  r.Int("slam_min_features_init", s.min_features_init);
  r.Int("slam_min_features_tracking", s.min_features_tracking);
  r.Int("has_mission", m.has_mission);
  const evp::mission_config_t& mi = m.mission;
  r.Int("mission_pattern", mi.pattern);
  r.Real("mission_altitude_m", mi.altitude_m);
  r.Real("mission_speed_m_s", mi.speed_m_s);
  r.Real("mission_field_length_m", mi.field_length_m);
  r.Real("mission_field_width_m", mi.field_width_m);
  r.Real("mission_row_spacing_m", mi.row_spacing_m);
  r.Real("mission_circle_radius_m", mi.circle_radius_m);
  r.Int("mission_circle_laps", mi.circle_laps);
  r.Real("mission_estimate_timeout_s", mi.estimate_timeout_s);
  r.Int("mission_num_waypoints", mi.num_waypoints);
  r.Text("mission_waypoints", JsonList(mi.waypoints, [](const evp::waypoint_t& w) {
           return "{\"position_m\":[" + JsonNumber(w.position_m[0]) + "," + JsonNumber(w.position_m[1]) +
                  "," + JsonNumber(w.position_m[2]) + "],\"speed_m_s\":" + JsonNumber(w.speed_m_s) +
                  ",\"hold_s\":" + JsonNumber(w.hold_s) + "}";
         }));
  r.Text("mission_data_folder", mi.data_folder);
  r.Int("has_link", m.has_link);
  r.Real("link_max_image_rate_hz", m.link.max_image_rate_hz);
  r.Real("link_pose_timeout_s", m.link.pose_timeout_s);
  r.Real("link_telemetry_rate_hz", m.link.telemetry_rate_hz);
  r.Text("map_path", m.map_path);
}

void Columns(const evp::body_state_t& m, Row& r, const Log2DbOptions&) {
  r.Header(m.header);
  r.Reals("position_m", m.position_m);
  r.Reals("orientation_wxyz", m.orientation_wxyz);
  r.Reals("velocity_m_s", m.velocity_m_s);
  r.Reals("angular_rate_rad_s", m.angular_rate_rad_s);
  r.Reals("camera_position_m", m.camera_position_m);
  r.Reals("camera_orientation_wxyz", m.camera_orientation_wxyz);
}

void Columns(const evp::slam_map_t& m, Row& r, const Log2DbOptions&) {
  r.Header(m.header);
  r.Int("frame_convention", m.frame_convention);
  r.Int("reset_counter", m.reset_counter);
  r.Int("num_keyframes", m.num_keyframes);
  r.Text("keyframes", JsonList(m.keyframes, [](const evp::keyframe_pose_t& k) {
           std::string s = "{\"id\":" + std::to_string(k.id) + ",\"utime\":" + std::to_string(k.utime) +
                           ",\"position_m\":[";
           for (int i = 0; i < 3; ++i) s += (i ? "," : "") + JsonNumber(k.position_m[i]);
           s += "],\"orientation_wxyz\":[";
           for (int i = 0; i < 4; ++i) s += (i ? "," : "") + JsonNumber(k.orientation_wxyz[i]);
           return s + "]}";
         }));
  r.Int("total_map_points", m.total_map_points);
  r.Int("num_points", m.num_points);
  r.Text("points_m", JsonList(m.points_m, [](const std::vector<float>& p) {
           std::string s = "[";
           for (std::size_t i = 0; i < p.size(); ++i) s += (i ? "," : "") + JsonNumber(p[i]);
           return s + "]";
         }));
}

void Columns(const evp::slam_status_t& m, Row& r, const Log2DbOptions&) {
  r.Header(m.header);
  r.Int("image_seq", m.image_seq);
  r.Int("tracking_state", m.tracking_state);
  r.Int("reset_counter", m.reset_counter);
  r.Int("num_keyframes", m.num_keyframes);
  r.Int("num_map_points", m.num_map_points);
  r.Int("tracked_features", m.tracked_features);
  r.Real("track_ms", m.track_ms);
  r.Real("local_mapping_ms", m.local_mapping_ms);
  r.Real("queue_latency_ms", m.queue_latency_ms);
  r.Int("images_received", m.images_received);
  r.Int("images_dropped", m.images_dropped);
  r.Int("images_rejected", m.images_rejected);
}

void Columns(const evp::node_status_t& m, Row& r, const Log2DbOptions&) {
  r.Header(m.header);
  r.Text("node", m.node);
  r.Text("vehicle_id", m.vehicle_id);
  r.Int("level", m.level);
  r.Text("message", m.message);
  r.Int("num_counters", m.num_counters);
  r.Text("counters", JsonList(m.counters, [](const evp::counter_t& c) {
           return "{\"name\":" + JsonString(c.name) + ",\"value\":" + std::to_string(c.value) + "}";
         }));
  r.Int("num_acks", m.num_acks);
  r.Text("acks", AcksJson(m.acks));
}

class Db {
 public:
  explicit Db(const std::string& path) : path_(path) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
      const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw RecordError("cannot create database " + path + ": " + msg);
    }
    Exec("PRAGMA journal_mode=OFF");
    Exec("PRAGMA synchronous=OFF");
    Exec("BEGIN");
  }
  ~Db() {
    for (auto& [name, st] : inserts_) sqlite3_finalize(st);
    sqlite3_close(db_);
  }
  void Exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : "?";
      sqlite3_free(err);
      throw RecordError(path_ + ": " + msg + " in: " + sql.substr(0, 200));
    }
  }
  /// Inserts `row` into `table`, creating the table (and its utime index) from the first row.
  void Insert(const std::string& table, const Row& row) {
    sqlite3_stmt*& st = inserts_[table];
    if (!st) {
      std::string create = "CREATE TABLE " + table + " (", names, marks;
      for (std::size_t i = 0; i < row.columns.size(); ++i) {
        const auto& c = row.columns[i];
        create += (i ? ", " : "") + c.name + " " + c.type;
        names += (i ? ", " : "") + c.name;
        marks += i ? ", ?" : "?";
      }
      Exec(create + ")");
      for (const char* indexed : {"utime"}) {
        for (const auto& c : row.columns) {
          if (c.name == indexed) Exec("CREATE INDEX " + table + "_" + indexed + " ON " + table + "(" + indexed + ")");
        }
      }
      const std::string sql = "INSERT INTO " + table + " (" + names + ") VALUES (" + marks + ")";
      if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
        throw RecordError(path_ + ": " + sqlite3_errmsg(db_));
      }
    }
    for (std::size_t i = 0; i < row.columns.size(); ++i) {
      const int k = static_cast<int>(i) + 1;
      const Value& v = row.columns[i].value;
      if (const auto* x = std::get_if<int64_t>(&v)) {
        sqlite3_bind_int64(st, k, *x);
      } else if (const auto* d = std::get_if<double>(&v)) {
        sqlite3_bind_double(st, k, *d);
      } else if (const auto* s = std::get_if<std::string>(&v)) {
        sqlite3_bind_text(st, k, s->data(), static_cast<int>(s->size()), SQLITE_TRANSIENT);
      } else if (const auto* b = std::get_if<std::vector<uint8_t>>(&v)) {
        sqlite3_bind_blob(st, k, b->data(), static_cast<int>(b->size()), SQLITE_STATIC);
      } else {
        sqlite3_bind_null(st, k);
      }
    }
    if (sqlite3_step(st) != SQLITE_DONE) throw RecordError(path_ + ": insert into " + table + ": " + sqlite3_errmsg(db_));
    sqlite3_reset(st);
  }
  void Commit() { Exec("COMMIT"); }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
  std::map<std::string, sqlite3_stmt*> inserts_;
};

int64_t Fingerprint(const std::vector<uint8_t>& d) {
  if (d.size() < 8) return 0;
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | d[static_cast<std::size_t>(i)];
  return static_cast<int64_t>(v);
}

/// Decodes one message type and writes its row.
struct TypeHandler {
  std::string table;
  std::function<bool(const LogEvent&, Row&, const Log2DbOptions&)> fill;  // false: undecodable
};

template <class T>
std::pair<int64_t, TypeHandler> Handler(const std::string& table) {
  return {T::getHash(), TypeHandler{table, [](const LogEvent& e, Row& r, const Log2DbOptions& o) {
                                      T m;
                                      const int n = m.decode(e.data.data(), 0, static_cast<int>(e.data.size()));
                                      if (n != static_cast<int>(e.data.size())) return false;
                                      Columns(m, r, o);
                                      return true;
                                    }}};
}

const std::map<int64_t, TypeHandler>& Handlers() {
  static const std::map<int64_t, TypeHandler> h = {
      Handler<evp::image_t>("image"),
      Handler<evp::pose_t>("pose"),
      Handler<evp::telemetry_t>("telemetry"),
      Handler<evp::mission_cmd_t>("mission_cmd"),
      Handler<evp::body_state_t>("body_state"),
      Handler<evp::slam_map_t>("slam_map"),
      Handler<evp::slam_status_t>("slam_status"),
      Handler<evp::node_status_t>("node_status"),
  };
  return h;
}

}  // namespace

std::string Log2DbReport::Summary() const {
  std::ostringstream s;
  s << "events: " << events << "\n";
  for (const auto& [table, n] : rows) s << "table " << table << ": " << n << " rows\n";
  for (const auto& [channel, n] : unknown) s << "unknown type on channel " << channel << ": " << n << " events\n";
  for (const auto& [channel, n] : undecodable) s << "undecodable on channel " << channel << ": " << n << " events\n";
  for (const LogDamage& d : damage) {
    s << "DAMAGE at byte offset " << d.offset << ": " << d.reason << " (" << d.skipped_bytes
      << " bytes skipped)\n";
  }
  return s.str();
}

Log2DbReport ExportLogToDb(const std::string& log_path, const std::string& db_path,
                           const Log2DbOptions& options) {
  LogReader log(log_path, options.resync);
  Db db(db_path);
  Log2DbReport report;
  std::map<std::string, std::pair<std::string, int64_t>> per_channel;  // channel -> (table, rows)
  LogEvent e;
  Row row;
  while (log.Next(&e)) {
    ++report.events;
    const auto it = Handlers().find(Fingerprint(e.data));
    if (it == Handlers().end()) {
      ++report.unknown[e.channel];
      continue;
    }
    row.columns.clear();
    row.Int("event", e.event_number);
    row.Text("channel", e.channel);
    row.Int("log_utime", e.utime);
    if (!it->second.fill(e, row, options)) {
      ++report.undecodable[e.channel];
      continue;
    }
    db.Insert(it->second.table, row);
    ++report.rows[it->second.table];
    auto& pc = per_channel[e.channel];
    pc.first = it->second.table;
    ++pc.second;
  }
  report.damage = log.damage();

  std::map<std::string, bool> all;
  for (const auto& kv : per_channel) all[kv.first] = true;
  for (const auto& kv : report.unknown) all[kv.first] = true;
  for (const auto& kv : report.undecodable) all[kv.first] = true;
  for (const auto& [channel, unused] : all) {
    Row r;
    r.Text("channel", channel);
    const auto pc = per_channel.find(channel);
    r.Text("type", pc != per_channel.end() ? pc->second.first : "");
    r.Int("messages", pc != per_channel.end() ? pc->second.second : 0);
    r.Int("unknown", report.unknown.count(channel) ? report.unknown.at(channel) : 0);
    r.Int("undecodable", report.undecodable.count(channel) ? report.undecodable.at(channel) : 0);
    db.Insert("channels", r);
  }
  auto info = [&](const std::string& k, const std::string& v) {
    Row r;
    r.Text("key", k);
    r.Text("value", v);
    db.Insert("log_info", r);
  };
  info("source", log_path);
  info("file_bytes", std::to_string(log.file_size()));
  info("events", std::to_string(report.events));
  info("intact", report.damage.empty() ? "yes" : "no");
  for (const LogDamage& d : report.damage) {
    info("damage", "offset " + std::to_string(d.offset) + ": " + d.reason + " (" +
                       std::to_string(d.skipped_bytes) + " bytes skipped)");
  }
  db.Commit();
  return report;
}

}  // namespace evp::record
