#pragma once
/// Trajectories to evaluate and the readers that load them: TUM, KITTI (+ times file), EuRoC
/// ground truth, behind a registry so more sources (LCM logs: POSE, GROUND_TRUTH, GPS in
/// TELEMETRY) plug in without touching the metrics.

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace evp::eval {

/// Input that cannot be evaluated: unreadable or malformed files (the message names the file and
/// line), or degenerate data (too few pairs, no time overlap, no motion). Never a number.
class EvalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One pose of a trajectory: world_from_camera (or world_from_body for EuRoC ground truth) at a
/// time. Frames are whatever the file uses; alignment takes care of a different world frame.
struct StampedPose {
  double t_s = 0.0;  ///< timestamp, seconds
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

/// Poses in strictly increasing time order.
struct Trajectory {
  std::string name;  ///< where it came from, for messages and legends
  std::vector<StampedPose> poses;
  /// Quaternions read with a norm off by more than 1e-3 (but at most 0.1) and normalized; the
  /// reader's caller reports them. Worse ones are errors.
  std::size_t renormalized = 0;
  double worst_norm_error = 0.0;
  std::size_t size() const { return poses.size(); }
};

/// What to read: a file (or folder) and its format.
struct TrajectoryInput {
  std::string path;
  std::string format = "tum";  ///< a format the registry knows: tum, kitti, euroc, ...
  std::string times_path;      ///< KITTI: the times file (one time per pose line); else unused
  std::string channel;         ///< log readers: which stream (e.g. POSE, GROUND_TRUTH, GPS)
};

/// Reads one kind of trajectory source. Implementations throw EvalError on bad input.
class TrajectoryReader {
 public:
  virtual ~TrajectoryReader() = default;
  virtual Trajectory Read(const TrajectoryInput& input) const = 0;
  /// One line for the usage text: "tum: timestamp tx ty tz qx qy qz qw".
  virtual std::string Describe() const = 0;
};

/// Readers by format name. evp-eval builds one with the built-in readers; a program linking an
/// LCM log reader adds it with Add("lcmlog", ...).
class ReaderRegistry {
 public:
  /// tum, kitti, euroc.
  static ReaderRegistry WithBuiltins();
  void Add(const std::string& format, std::unique_ptr<TrajectoryReader> reader);
  /// Reads with the reader of input.format; EvalError for an unknown format.
  Trajectory Read(const TrajectoryInput& input) const;
  std::vector<std::string> Formats() const;
  std::string Describe() const;

 private:
  std::map<std::string, std::shared_ptr<const TrajectoryReader>> readers_;
};

/// TUM RGB-D format: `timestamp tx ty tz qx qy qz qw` per line ('#' comments, blank lines;
/// commas accepted as separators). `origin` names the text in error messages.
Trajectory ParseTum(const std::string& text, const std::string& origin);
/// KITTI odometry poses: 12 numbers per line, the row-major 3x4 [R|t]. `times` holds one
/// timestamp (s) per line; empty = the line index (1 s per frame) is used as the time.
Trajectory ParseKitti(const std::string& poses, const std::string& times,
                      const std::string& origin);
/// EuRoC state_groundtruth_estimate0/data.csv: `timestamp_ns, px, py, pz, qw, qx, qy, qz, ...`.
Trajectory ParseEuroc(const std::string& text, const std::string& origin);

/// Writes a trajectory in TUM format (full precision), for tests and aligned outputs.
std::string FormatTum(const Trajectory& trajectory);

/// Reads a whole file; EvalError if it cannot be opened.
std::string ReadTextFile(const std::string& path);

}  // namespace evp::eval
