#pragma once
/// Mission descriptions (what the base station sends in mission_config_t, or a YAML file),
/// their validation against limits, and their expansion into a reference trajectory.

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "evp/flight/trajectory.h"

namespace evp::flight {

/// One waypoint, world ENU (origin at take-off).
struct WaypointSpec {
  std::vector<double> position_m = {0.0, 0.0, 0.0};  ///< x y z; z is the height above take-off
  double speed_m_s = 0.0;  ///< towards this waypoint; <= 0: the mission speed
  double hold_s = 0.0;     ///< hover time at the waypoint
  template <class V>
  void Fields(V& v) {
    v("position_m", position_m, "m, world x y z");
    v("speed_m_s", speed_m_s, "m/s, <=0 = mission speed");
    v("hold_s", hold_s, "s");
  }
};

/// A mission, as in mission_config_t. pattern: "lawnmower", "circle" or "waypoints".
struct MissionSpec {
  std::string pattern = "lawnmower";
  double altitude_m = 10.0;        ///< flight height above take-off
  double speed_m_s = 2.0;          ///< cruise speed
  double field_length_m = 30.0;    ///< lawnmower: length of each row (along x)
  double field_width_m = 20.0;     ///< lawnmower: extent across the rows (along y)
  double row_spacing_m = 5.0;      ///< lawnmower: distance between flown rows
  double circle_radius_m = 2.2;    ///< circle: radius, centred on the take-off point
  int circle_laps = 1;
  double estimate_timeout_s = 1.0; ///< failsafe: no usable pose for this long -> hover, land
  std::vector<WaypointSpec> waypoints;
  std::string data_folder = "";    ///< where the base station records ("" = logs/)

  template <class V>
  void Fields(V& v) {
    v("pattern", pattern, "lawnmower | circle | waypoints");
    v("altitude_m", altitude_m, "m");
    v("speed_m_s", speed_m_s, "m/s");
    v("field_length_m", field_length_m, "m");
    v("field_width_m", field_width_m, "m");
    v("row_spacing_m", row_spacing_m, "m");
    v("circle_radius_m", circle_radius_m, "m");
    v("circle_laps", circle_laps, "");
    v("estimate_timeout_s", estimate_timeout_s, "s");
    v("waypoints", waypoints, "");
    v("data_folder", data_folder, "");
  }
  /// Throws ConfigError if ValidateMission with the default limits refuses it.
  void Check() const;
};

/// What a mission may ask for.
struct MissionLimits {
  double min_altitude_m = 0.5;
  double max_altitude_m = 120.0;
  double min_speed_m_s = 0.1;
  double max_speed_m_s = 12.0;
  double max_field_m = 2000.0;       ///< field length/width and waypoint distance from origin
  double min_row_spacing_m = 0.2;
  int max_rows = 500;
  double min_circle_radius_m = 0.3;
  double max_circle_radius_m = 500.0;
  int max_circle_laps = 100;
  double min_estimate_timeout_s = 0.05;
  double max_estimate_timeout_s = 60.0;
  int max_waypoints = 1000;
  double max_hold_s = 600.0;
  template <class V>
  void Fields(V& v) {
    v("min_altitude_m", min_altitude_m, "m");
    v("max_altitude_m", max_altitude_m, "m");
    v("min_speed_m_s", min_speed_m_s, "m/s");
    v("max_speed_m_s", max_speed_m_s, "m/s");
    v("max_field_m", max_field_m, "m");
    v("min_row_spacing_m", min_row_spacing_m, "m");
    v("max_rows", max_rows, "");
    v("min_circle_radius_m", min_circle_radius_m, "m");
    v("max_circle_radius_m", max_circle_radius_m, "m");
    v("max_circle_laps", max_circle_laps, "");
    v("min_estimate_timeout_s", min_estimate_timeout_s, "s");
    v("max_estimate_timeout_s", max_estimate_timeout_s, "s");
    v("max_waypoints", max_waypoints, "");
    v("max_hold_s", max_hold_s, "s");
  }
  void Check() const;
};

/// nullopt if the mission can be flown within `limits`, else why not (for a refusal).
std::optional<std::string> ValidateMission(const MissionSpec& mission, const MissionLimits& limits);

/// Appends the mission pattern to `trajectory`, starting at rest at `start` (above the take-off
/// point, at mission altitude) and ending at rest at its last point. The mission must be valid.
/// Lawnmower: rows along +x of field_length_m, stepping row_spacing_m along +y over
/// field_width_m, alternating direction, from `start`. Circle: centred on `start`, a line out to
/// the radius (east), then circle_laps counter-clockwise laps. Waypoints: lines between them,
/// holding at each.
void AppendMissionTrajectory(const MissionSpec& mission, const Eigen::Vector3d& start,
                             double accel_m_s2, Trajectory* trajectory);

}  // namespace evp::flight
