#pragma once
/// Scripted flights for rendered datasets: a circle, a straight line or a lawnmower over crop
/// rows, flown at constant altitude and speed with smooth speed ramps, a yaw that follows the
/// path smoothly, the attitude a multirotor needs for its accelerations, and a small seeded
/// wobble of attitude and altitude. Pure computation.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace evp::render {

/// body_from_camera of the downward camera (docs/architecture.md): camera x = body -y, camera
/// y = body -x, camera z = body -z; the image top points to the body's forward axis.
Eigen::Isometry3d DownwardBodyFromCamera();

/// A circle flown counter-clockwise (seen from above), starting at angle start_deg from east.
struct CircleOptions {
  double centre_x_m = 0.0;  ///< field frame, m
  double centre_y_m = 0.0;  ///< field frame, m
  double radius_m = 2.2;
  double laps = 1.0;
  double start_deg = 0.0;
  template <class V>
  void Fields(V& v) {
    v("centre_x_m", centre_x_m, "m");
    v("centre_y_m", centre_y_m, "m");
    v("radius_m", radius_m, "m");
    v("laps", laps, "");
    v("start_deg", start_deg, "deg");
  }
};

/// A straight line, or the first row of a lawnmower: starts at (start_x_m, start_y_m) heading
/// heading_deg (counter-clockwise from east).
struct LineOptions {
  double start_x_m = 0.0;
  double start_y_m = 0.0;
  double heading_deg = 0.0;
  double length_m = 30.0;
  template <class V>
  void Fields(V& v) {
    v("start_x_m", start_x_m, "m");
    v("start_y_m", start_y_m, "m");
    v("heading_deg", heading_deg, "deg");
    v("length_m", length_m, "m");
  }
};

/// Parallel rows of `length_m` (the first along LineOptions' start and heading, the next ones
/// `spacing_m` to its left), joined by half-circle turns of radius spacing/2.
struct LawnmowerOptions {
  int rows = 4;
  double spacing_m = 8.0;
  template <class V>
  void Fields(V& v) {
    v("rows", rows, "");
    v("spacing_m", spacing_m, "m");
  }
};

/// Small random attitude and altitude motion on top of the planned flight (a sum of three
/// sinusoids per axis with seeded frequencies and phases).
struct WobbleOptions {
  double roll_pitch_deg = 0.8;  ///< RMS of roll and pitch wobble, deg
  double yaw_deg = 0.5;         ///< RMS of yaw wobble, deg
  double altitude_m = 0.03;     ///< RMS of altitude wobble, m
  double frequency_hz = 0.6;    ///< base frequency; the others are about 1.7x and 2.9x it
  template <class V>
  void Fields(V& v) {
    v("roll_pitch_deg", roll_pitch_deg, "deg");
    v("yaw_deg", yaw_deg, "deg");
    v("altitude_m", altitude_m, "m");
    v("frequency_hz", frequency_hz, "Hz");
  }
};

/// The flight. Positions are in the field frame (the frame the ground texture is placed in,
/// ENU, ground at z = 0).
struct FlightPathOptions {
  std::string type = "circle";       ///< circle | line | lawnmower
  double altitude_m = 10.0;          ///< height above ground, m
  double speed_m_s = 2.0;            ///< cruise speed, m/s
  double accel_m_s2 = 0.8;           ///< speed ramp at start and end, m/s^2
  double hover_s = 1.0;              ///< hover before and after the path, s
  std::string yaw_mode = "tangent";  ///< tangent (nose along the path) | fixed
  double yaw_deg = 90.0;             ///< heading for yaw_mode fixed, deg from east
  double yaw_smoothing_s = 0.4;      ///< Gaussian smoothing of the heading, s
  double path_smoothing_s = 0.2;     ///< Gaussian smoothing of the position (continuous tilt), s
  CircleOptions circle;
  LineOptions line;  ///< the line, and the lawnmower's first row
  LawnmowerOptions lawnmower;
  WobbleOptions wobble;
  uint64_t seed = 1;  ///< wobble seed

  template <class V>
  void Fields(V& v) {
    v("type", type, "circle|line|lawnmower");
    v("altitude_m", altitude_m, "m");
    v("speed_m_s", speed_m_s, "m/s");
    v("accel_m_s2", accel_m_s2, "m/s^2");
    v("hover_s", hover_s, "s");
    v("yaw_mode", yaw_mode, "tangent|fixed");
    v("yaw_deg", yaw_deg, "deg");
    v("yaw_smoothing_s", yaw_smoothing_s, "s");
    v("path_smoothing_s", path_smoothing_s, "s");
    v("circle", circle, "");
    v("line", line, "");
    v("lawnmower", lawnmower, "");
    v("wobble", wobble, "");
    v("seed", seed, "");
  }
  /// Throws ConfigError on an unknown type or values out of range.
  void Check() const;
};

/// The state of the body at a time.
struct BodyState {
  double t_s = 0.0;
  Eigen::Isometry3d world_from_body = Eigen::Isometry3d::Identity();  ///< field frame, FLU body
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();             ///< field frame
  double roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;  ///< Z-Y-X Euler angles of the body
};

/// A flight sampled finely in time (500 Hz) and interpolated; immutable after construction.
class FlightPath {
 public:
  /// Throws ConfigError if the options fail Check().
  explicit FlightPath(const FlightPathOptions& options);
  /// Total time from the start of the first hover to the end of the last one, s.
  double duration_s() const { return duration_s_; }
  /// Length of the planned path (without the wobble), m.
  double length_m() const { return length_m_; }
  /// The state at time t (clamped to [0, duration]).
  BodyState At(double t_s) const;

 private:
  double dt_s_ = 0.002;
  double duration_s_ = 0.0, length_m_ = 0.0;
  std::vector<Eigen::Vector3d> position_, velocity_;
  std::vector<Eigen::Vector3d> rpy_;  // roll, pitch, yaw (unwrapped)
};

}  // namespace evp::render
