#pragma once
// Helpers of the system tests: the real EVP programs as child processes in a run directory,
// evp-mission as the test's eyes on TELEMETRY, and the recorded LCM log decoded afterwards
// (mission states, position source, poses, ground truth) and scored with evp-eval.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <regex>
#include <string>
#include <vector>

#include "evp/body_state_t.hpp"
#include "evp/common/channels.h"
#include "evp/pose_t.hpp"
#include "evp/record/log_reader.h"
#include "evp/telemetry_t.hpp"
#include "procman/test_processes.h"

namespace evp::system_test {

using procman::test::ChildProcess;
using procman::test::Eventually;
using procman::test::FindProcesses;
using procman::test::ReadFile;
using procman::test::TempDir;

/// The source tree (EVP_SOURCE_DIR, set by evp_add_test).
inline std::string SourceDir() {
  const char* d = std::getenv("EVP_SOURCE_DIR");
  return d ? d : ".";
}

/// The short test mission every system test flies (config/test).
inline const char* kShortMission = "config/test/short_lawnmower.yaml";

/// A working directory for one run, like a deployment's: `config` is the repository's config/
/// (a symlink), the recorder writes `logs/` here. The test process changes into it (children
/// inherit it) and back on destruction. Also puts the built programs first on PATH (deputies
/// and evp-fly-mission find them there, as in a deployment). Removed at the end unless the
/// test failed or EVP_KEEP_RUN_DIR is set (then its path is printed, for the outputs and logs).
class RunDir {
 public:
  RunDir() {
    char tmpl[] = "/tmp/evp-system-test-XXXXXX";
    const char* d = mkdtemp(tmpl);
    if (!d) return;
    path_ = d;
    std::error_code ec;
    std::filesystem::create_directory_symlink(SourceDir() + "/config", path_ + "/config", ec);
    if (ec) return;
    old_cwd_ = std::filesystem::current_path(ec);
    if (chdir(path_.c_str()) != 0) return;
    const char* path = std::getenv("PATH");
    setenv("PATH", (procman::test::BinDir() + ":" + (path ? path : "/usr/bin:/bin")).c_str(), 1);
    ok_ = true;
  }
  ~RunDir() {
    if (!old_cwd_.empty() && chdir(old_cwd_.c_str()) != 0) std::perror("chdir");
    if (path_.empty()) return;
    if (std::getenv("EVP_KEEP_RUN_DIR") || ::testing::Test::HasFailure()) {
      std::cout << "run directory kept: " << path_ << "\n";
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  RunDir(const RunDir&) = delete;
  RunDir& operator=(const RunDir&) = delete;
  bool ok() const { return ok_; }
  const std::string& path() const { return path_; }
  /// A file of the run directory.
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
  std::filesystem::path old_cwd_;
  bool ok_ = false;
};

/// Runs a shell command line; returns its exit code (-1 if it did not exit normally) and, in
/// `out`, its stdout and stderr.
inline int RunCommand(const std::string& command, std::string* out) {
  out->clear();
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out->append(buf, n);
  const int st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// `evp-mission ARGS` (run through `netns_prefix`, e.g. "ip netns exec NS ", if given).
inline int Mission(const std::string& args, std::string* out, const std::string& netns_prefix = "") {
  return RunCommand(netns_prefix + procman::test::BinDir() + "/evp-mission " + args, out);
}

/// The recording evp-record made in `dir` (its newest <prefix>-*.lcm.00), or "".
inline std::string FindLog(const std::string& dir) {
  std::string newest;
  std::filesystem::file_time_type newest_time{};
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() < 7 || name.substr(name.size() - 7) != ".lcm.00") continue;
    if (newest.empty() || e.last_write_time() > newest_time) {
      newest = e.path().string();
      newest_time = e.last_write_time();
    }
  }
  return newest;
}

/// One TELEMETRY message of a recording.
struct TelemetrySample {
  int64_t utime = 0;  ///< telemetry time (simulator clock), microseconds
  int state = -1;     ///< telemetry_t.MISSION_*
  int source = -1;    ///< telemetry_t.SOURCE_*
  bool estimation_enabled = false;
  int64_t images_sent = 0;
  int64_t poses_received = 0;
};

/// One POSE message of a recording.
struct PoseSample {
  int64_t utime = 0;  ///< capture time of its image
  int64_t log_utime = 0;  ///< when the recorder received it
  int tracking_state = -1;
  int reset_counter = -1;
  bool metric = false;
  double position_m[3] = {0, 0, 0};          ///< world_from_camera translation
  double orientation_wxyz[4] = {1, 0, 0, 0};  ///< world_from_camera rotation
};

/// One GROUND_TRUTH message: the simulator's true body position.
struct TruthSample {
  int64_t utime = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

/// What a recording shows of the flight.
struct FlightRecord {
  std::vector<TelemetrySample> telemetry;
  std::vector<PoseSample> poses;
  std::vector<TruthSample> truth;
  int64_t images = 0;
  int64_t undecodable = 0;
  int64_t damaged_regions = 0;

  /// The mission states in the order they occurred (consecutive repeats collapsed).
  std::vector<int> States() const {
    std::vector<int> s;
    for (const auto& t : telemetry) {
      if (s.empty() || s.back() != t.state) s.push_back(t.state);
    }
    return s;
  }
  /// The first telemetry sample with `state` at or after `from_utime`, or nullptr.
  const TelemetrySample* First(int state, int64_t from_utime = 0) const {
    for (const auto& t : telemetry) {
      if (t.state == state && t.utime >= from_utime) return &t;
    }
    return nullptr;
  }
  /// Seconds of telemetry in `state` with position source `source` (-1: any).
  double SecondsIn(int state, int source = -1) const {
    double s = 0;
    for (std::size_t i = 1; i < telemetry.size(); ++i) {
      const auto& t = telemetry[i - 1];
      if (t.state == state && (source < 0 || t.source == source)) {
        s += (telemetry[i].utime - t.utime) * 1e-6;
      }
    }
    return s;
  }
  /// The true position closest in time to `utime`.
  Eigen::Vector3d TruthAt(int64_t utime) const {
    const TruthSample* best = nullptr;
    for (const auto& t : truth) {
      if (!best || std::llabs(t.utime - utime) < std::llabs(best->utime - utime)) best = &t;
    }
    return best ? best->position_m : Eigen::Vector3d::Constant(NAN);
  }
};

/// Decodes the TELEMETRY, POSE, GROUND_TRUTH and IMAGE events of an LCM log.
inline FlightRecord ReadFlightLog(const std::string& path) {
  FlightRecord r;
  record::LogReader log(path);
  record::LogEvent e;
  while (log.Next(&e)) {
    const int n = static_cast<int>(e.data.size());
    if (e.channel == channels::kTelemetry) {
      evp::telemetry_t m;
      if (m.decode(e.data.data(), 0, n) != n) { ++r.undecodable; continue; }
      r.telemetry.push_back({m.header.utime, m.mission_state, m.position_source,
                             m.estimation_enabled != 0, m.images_sent, m.poses_received});
    } else if (e.channel == channels::kPose) {
      evp::pose_t m;
      if (m.decode(e.data.data(), 0, n) != n) { ++r.undecodable; continue; }
      PoseSample p{m.header.utime, e.utime, m.tracking_state, m.reset_counter,
                   m.frame_convention == evp::pose_t::FRAME_WORLD_METRIC};
      for (int i = 0; i < 3; ++i) p.position_m[i] = m.position_m[i];
      for (int i = 0; i < 4; ++i) p.orientation_wxyz[i] = m.orientation_wxyz[i];
      r.poses.push_back(p);
    } else if (e.channel == channels::kGroundTruth) {
      evp::body_state_t m;
      if (m.decode(e.data.data(), 0, n) != n) { ++r.undecodable; continue; }
      r.truth.push_back({m.header.utime, Eigen::Vector3d(m.position_m[0], m.position_m[1],
                                                         m.position_m[2])});
    } else if (e.channel == channels::kImage) {
      ++r.images;
    }
  }
  r.damaged_regions = static_cast<int64_t>(log.damage().size());
  return r;
}

/// The figures evp-eval ate prints.
struct AteFigures {
  double rmse_m = NAN;
  double max_m = NAN;
  long pairs = 0;
  double gt_length_m = NAN;
  std::string output;  ///< evp-eval's whole output
};

/// The reset counter of the map the drone landed with: that of the newest tracking metric pose
/// before the LANDED telemetry (-1 if none). A recording can hold several maps (tracking lost,
/// a new map, or a respawned evp-slam); one rigid alignment cannot fit two.
inline int FlownMap(const FlightRecord& r) {
  int64_t landed = INT64_MAX;
  for (const auto& t : r.telemetry) {
    if (t.state == evp::telemetry_t::MISSION_LANDED) { landed = t.utime; break; }
  }
  int map = -1;
  for (const auto& p : r.poses) {
    if (p.utime <= landed && p.metric && p.tracking_state == evp::pose_t::STATE_OK) map = p.reset_counter;
  }
  return map;
}

/// Writes the tracking poses of map `reset_counter` as a TUM file (timestamp_s tx ty tz qx qy
/// qz qw); returns how many.
inline int WriteMapTum(const FlightRecord& r, int reset_counter, const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return 0;
  int n = 0;
  for (const auto& p : r.poses) {
    if (p.reset_counter != reset_counter || !p.metric ||
        (p.tracking_state != evp::pose_t::STATE_OK &&
         p.tracking_state != evp::pose_t::STATE_RELOCALIZED)) {
      continue;
    }
    std::fprintf(f, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.utime * 1e-6, p.position_m[0],
                 p.position_m[1], p.position_m[2], p.orientation_wxyz[1], p.orientation_wxyz[2],
                 p.orientation_wxyz[3], p.orientation_wxyz[0]);
    ++n;
  }
  std::fclose(f);
  return n;
}

/// Scores the map the drone flew home on (FlownMap) against GROUND_TRUTH of one recording with
/// evp-eval (rigid SE(3) alignment, as scripts/sim-mission does for the whole log); false if
/// there is no such map or evp-eval failed.
inline bool EvalAte(const std::string& log, AteFigures* f) {
  const FlightRecord r = ReadFlightLog(log);
  const int map = FlownMap(r);
  const std::string tum = log + ".flown-map.tum";
  if (map < 0 || WriteMapTum(r, map, tum) == 0) {
    f->output = "no tracking metric map before the landing in " + log;
    return false;
  }
  const int rc = RunCommand(procman::test::BinDir() + "/evp-eval ate --gt " + log +
                         " --gt-format lcmlog --gt-channel GROUND_TRUTH --est " + tum +
                         " --est-format tum --align se3 --max-dt 0.005",
                     &f->output);
  std::smatch m;
  if (std::regex_search(f->output, m, std::regex("ATE RMSE: ([0-9.eE+-]+) m"))) f->rmse_m = std::stod(m[1]);
  if (std::regex_search(f->output, m, std::regex("\nmax: ([0-9.eE+-]+) m"))) f->max_m = std::stod(m[1]);
  if (std::regex_search(f->output, m, std::regex("pairs: ([0-9]+)"))) f->pairs = std::stol(m[1]);
  if (std::regex_search(f->output, m, std::regex("ground-truth path: ([0-9.eE+-]+) m"))) {
    f->gt_length_m = std::stod(m[1]);
  }
  return rc == 0;
}

/// Mission state names for messages (telemetry_t.MISSION_*).
inline std::string StateNames(const std::vector<int>& states) {
  static const char* kNames[] = {"IDLE",      "CONFIGURED", "TAKING_OFF", "FLYING",  "PAUSED",
                                 "RETURNING", "LANDING",    "LANDED",     "FAILSAFE"};
  std::string s;
  for (int st : states) {
    s += (s.empty() ? "" : " ") + std::string(st >= 0 && st < 9 ? kNames[st] : "?");
  }
  return s;
}

}  // namespace evp::system_test
