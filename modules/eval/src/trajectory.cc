#include "evp/eval/trajectory.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace evp::eval {

namespace {

// Splits a line into numbers (whitespace or commas); false with `bad` set on a non-number.
bool SplitNumbers(const std::string& line, std::vector<double>* out, std::string* bad) {
  out->clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (std::isspace(static_cast<unsigned char>(line[i])) || line[i] == ','))
      ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j])) && line[j] != ',')
      ++j;
    const std::string token = line.substr(i, j - i);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || errno == ERANGE || !std::isfinite(v)) {
      *bad = token;
      return false;
    }
    out->push_back(v);
    i = j;
  }
  return true;
}

bool IsBlankOrComment(const std::string& line) {
  for (char c : line) {
    if (c == '#') return true;
    if (!std::isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

[[noreturn]] void Fail(const std::string& origin, int line, const std::string& what) {
  throw EvalError(origin + ":" + std::to_string(line) + ": " + what);
}

// Calls fn(line_number, numbers) for each data line.
template <class Fn>
void ForEachDataLine(const std::string& text, const std::string& origin, bool skip_header, Fn fn) {
  std::istringstream in(text);
  std::string line;
  int number = 0;
  std::vector<double> values;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (IsBlankOrComment(line)) continue;
    std::string bad;
    if (!SplitNumbers(line, &values, &bad)) {
      if (skip_header && number == 1) continue;  // a CSV header without '#'
      Fail(origin, number, "not a number: '" + bad + "'");
    }
    fn(number, values);
  }
}

// Quaternion norms within kNormTolerance of 1 are printing precision; up to kNormLimit they are
// normalized and counted; beyond that the line is an error.
constexpr double kNormTolerance = 1e-3;
constexpr double kNormLimit = 0.1;

Eigen::Quaterniond CheckedQuaternion(double w, double x, double y, double z,
                                     const std::string& origin, int line, Trajectory* t) {
  Eigen::Quaterniond q(w, x, y, z);
  const double n = q.norm();
  if (!(n > 1e-6)) Fail(origin, line, "zero quaternion");
  const double err = std::abs(n - 1.0);
  if (err > kNormLimit) {
    Fail(origin, line, "quaternion not unit (norm " + std::to_string(n) + ")");
  }
  if (err > kNormTolerance) {
    ++t->renormalized;
    t->worst_norm_error = std::max(t->worst_norm_error, err);
  }
  q.normalize();
  return q;
}

void AppendIncreasing(Trajectory* t, const StampedPose& p, const std::string& origin, int line) {
  if (!t->poses.empty() && !(p.t_s > t->poses.back().t_s)) {
    Fail(origin, line, "timestamp " + std::to_string(p.t_s) + " not after the previous one");
  }
  t->poses.push_back(p);
}

void RequireSome(const Trajectory& t, const std::string& origin) {
  if (t.poses.empty()) throw EvalError(origin + ": no poses");
}

class TumReader : public TrajectoryReader {
 public:
  Trajectory Read(const TrajectoryInput& in) const override {
    return ParseTum(ReadTextFile(in.path), in.path);
  }
  std::string Describe() const override { return "tum: lines 'timestamp_s tx ty tz qx qy qz qw'"; }
};

class KittiReader : public TrajectoryReader {
 public:
  Trajectory Read(const TrajectoryInput& in) const override {
    return ParseKitti(ReadTextFile(in.path),
                      in.times_path.empty() ? "" : ReadTextFile(in.times_path), in.path);
  }
  std::string Describe() const override {
    return "kitti: lines of a row-major 3x4 [R|t]; times from --gt-times/--est-times (else the "
           "line index, 1 s per frame)";
  }
};

class EurocReader : public TrajectoryReader {
 public:
  Trajectory Read(const TrajectoryInput& in) const override {
    namespace fs = std::filesystem;
    std::string path = in.path;
    if (fs::is_directory(path)) {
      for (const char* sub : {"state_groundtruth_estimate0/data.csv",
                              "mav0/state_groundtruth_estimate0/data.csv", "data.csv"}) {
        if (fs::exists(fs::path(in.path) / sub)) {
          path = (fs::path(in.path) / sub).string();
          break;
        }
      }
    }
    return ParseEuroc(ReadTextFile(path), path);
  }
  std::string Describe() const override {
    return "euroc: state_groundtruth_estimate0/data.csv (timestamp_ns, p xyz, q wxyz, ...) or "
           "the sequence folder";
  }
};

}  // namespace

std::string ReadTextFile(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw EvalError(path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EvalError(path + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Trajectory ParseTum(const std::string& text, const std::string& origin) {
  Trajectory t;
  t.name = origin;
  ForEachDataLine(text, origin, false, [&](int line, const std::vector<double>& v) {
    if (v.size() != 8) {
      Fail(origin, line,
           "expected 8 numbers 'timestamp tx ty tz qx qy qz qw', got " + std::to_string(v.size()));
    }
    StampedPose p;
    p.t_s = v[0];
    p.world_from_camera.linear() =
        CheckedQuaternion(v[7], v[4], v[5], v[6], origin, line, &t).toRotationMatrix();
    p.world_from_camera.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    AppendIncreasing(&t, p, origin, line);
  });
  RequireSome(t, origin);
  return t;
}

Trajectory ParseKitti(const std::string& poses, const std::string& times,
                      const std::string& origin) {
  std::vector<double> stamps;
  const bool have_times = !times.empty();
  if (have_times) {
    ForEachDataLine(times, origin + " (times)", false, [&](int line, const std::vector<double>& v) {
      if (v.size() != 1) Fail(origin + " (times)", line, "expected one timestamp per line");
      stamps.push_back(v[0]);
    });
  }
  Trajectory t;
  t.name = origin;
  std::size_t index = 0;
  ForEachDataLine(poses, origin, false, [&](int line, const std::vector<double>& v) {
    if (v.size() != 12) {
      Fail(origin, line,
           "expected 12 numbers (3x4 [R|t] row-major), got " + std::to_string(v.size()));
    }
    if (have_times && index >= stamps.size()) {
      Fail(origin, line, "more poses than timestamps (" + std::to_string(stamps.size()) + ")");
    }
    Eigen::Matrix3d r;
    r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > 1e-3 || r.determinant() < 0) {
      Fail(origin, line, "the 3x3 part is not a rotation");
    }
    // Re-orthonormalize the printed rotation (KITTI files carry ~7 digits).
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
    StampedPose p;
    p.t_s = have_times ? stamps[index] : double(index);
    p.world_from_camera.linear() = svd.matrixU() * svd.matrixV().transpose();
    p.world_from_camera.translation() = Eigen::Vector3d(v[3], v[7], v[11]);
    AppendIncreasing(&t, p, origin, line);
    ++index;
  });
  if (have_times && index != stamps.size()) {
    throw EvalError(origin + ": " + std::to_string(index) + " poses but " +
                    std::to_string(stamps.size()) + " timestamps");
  }
  RequireSome(t, origin);
  return t;
}

Trajectory ParseEuroc(const std::string& text, const std::string& origin) {
  Trajectory t;
  t.name = origin;
  ForEachDataLine(text, origin, true, [&](int line, const std::vector<double>& v) {
    if (v.size() < 8) {
      Fail(origin, line,
           "expected at least 8 values 'timestamp_ns, px, py, pz, qw, qx, qy, qz', got " +
               std::to_string(v.size()));
    }
    StampedPose p;
    p.t_s = v[0] * 1e-9;
    p.world_from_camera.linear() =
        CheckedQuaternion(v[4], v[5], v[6], v[7], origin, line, &t).toRotationMatrix();
    p.world_from_camera.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    AppendIncreasing(&t, p, origin, line);
  });
  RequireSome(t, origin);
  return t;
}

std::string FormatTum(const Trajectory& trajectory) {
  std::string out;
  char buf[256];
  for (const auto& p : trajectory.poses) {
    const Eigen::Quaterniond q(p.world_from_camera.linear());
    const Eigen::Vector3d& x = p.world_from_camera.translation();
    std::snprintf(buf, sizeof(buf), "%.9f %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n", p.t_s, x.x(),
                  x.y(), x.z(), q.x(), q.y(), q.z(), q.w());
    out += buf;
  }
  return out;
}

ReaderRegistry ReaderRegistry::WithBuiltins() {
  ReaderRegistry r;
  r.Add("tum", std::make_unique<TumReader>());
  r.Add("kitti", std::make_unique<KittiReader>());
  r.Add("euroc", std::make_unique<EurocReader>());
  return r;
}

void ReaderRegistry::Add(const std::string& format, std::unique_ptr<TrajectoryReader> reader) {
  readers_[format] = std::move(reader);
}

Trajectory ReaderRegistry::Read(const TrajectoryInput& input) const {
  const auto it = readers_.find(input.format);
  if (it == readers_.end()) {
    std::string known;
    for (const auto& kv : readers_) known += (known.empty() ? "" : ", ") + kv.first;
    throw EvalError("unknown trajectory format '" + input.format + "' (known: " + known + ")");
  }
  return it->second->Read(input);
}

std::vector<std::string> ReaderRegistry::Formats() const {
  std::vector<std::string> out;
  for (const auto& kv : readers_) out.push_back(kv.first);
  return out;
}

std::string ReaderRegistry::Describe() const {
  std::string out;
  for (const auto& kv : readers_) out += "  " + kv.second->Describe() + "\n";
  return out;
}

}  // namespace evp::eval
