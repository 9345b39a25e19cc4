#include "evp/flight/mission.h"

#include <cmath>
#include <sstream>

#include "evp/common/options.h"

namespace evp::flight {

namespace {
std::string Num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}
std::string Range(const char* name, double value, double lo, double hi, const char* unit) {
  return std::string(name) + " " + Num(value) + " " + unit + " out of range [" + Num(lo) + ", " +
         Num(hi) + "]";
}
}  // namespace

void MissionSpec::Check() const {
  if (auto why = ValidateMission(*this, MissionLimits{})) throw ConfigError("mission: " + *why);
}

void MissionLimits::Check() const {
  EVP_CONFIG_CHECK(min_altitude_m > 0 && max_altitude_m > min_altitude_m, "limits altitude");
  EVP_CONFIG_CHECK(min_speed_m_s > 0 && max_speed_m_s > min_speed_m_s, "limits speed");
  EVP_CONFIG_CHECK(max_field_m > 0 && min_row_spacing_m > 0 && max_rows > 0, "limits field");
  EVP_CONFIG_CHECK(min_circle_radius_m > 0 && max_circle_radius_m > min_circle_radius_m &&
                       max_circle_laps > 0,
                   "limits circle");
  EVP_CONFIG_CHECK(min_estimate_timeout_s > 0 && max_estimate_timeout_s > min_estimate_timeout_s,
                   "limits estimate timeout");
  EVP_CONFIG_CHECK(max_waypoints > 0 && max_hold_s >= 0, "limits waypoints");
}

std::optional<std::string> ValidateMission(const MissionSpec& m, const MissionLimits& l) {
  const double nums[] = {m.altitude_m, m.speed_m_s, m.field_length_m, m.field_width_m,
                         m.row_spacing_m, m.circle_radius_m, m.estimate_timeout_s};
  for (double x : nums) {
    if (!std::isfinite(x)) return "mission parameters must be finite (NaN or infinity given)";
  }
  if (m.altitude_m < l.min_altitude_m || m.altitude_m > l.max_altitude_m) {
    return Range("altitude_m", m.altitude_m, l.min_altitude_m, l.max_altitude_m, "m");
  }
  if (m.speed_m_s < l.min_speed_m_s || m.speed_m_s > l.max_speed_m_s) {
    return Range("speed_m_s", m.speed_m_s, l.min_speed_m_s, l.max_speed_m_s, "m/s");
  }
  if (m.estimate_timeout_s < l.min_estimate_timeout_s ||
      m.estimate_timeout_s > l.max_estimate_timeout_s) {
    return Range("estimate_timeout_s", m.estimate_timeout_s, l.min_estimate_timeout_s,
                 l.max_estimate_timeout_s, "s");
  }
  if (m.pattern == "lawnmower") {
    if (m.field_length_m <= 0 || m.field_length_m > l.max_field_m) {
      return Range("field_length_m", m.field_length_m, 0, l.max_field_m, "m");
    }
    if (m.field_width_m < 0 || m.field_width_m > l.max_field_m) {
      return Range("field_width_m", m.field_width_m, 0, l.max_field_m, "m");
    }
    if (m.row_spacing_m < l.min_row_spacing_m || m.row_spacing_m > l.max_field_m) {
      return Range("row_spacing_m", m.row_spacing_m, l.min_row_spacing_m, l.max_field_m, "m");
    }
    const double rows = std::floor(m.field_width_m / m.row_spacing_m + 1e-9) + 1;
    if (rows > l.max_rows) return "lawnmower has " + Num(rows) + " rows, at most " + Num(l.max_rows);
  } else if (m.pattern == "circle") {
    if (m.circle_radius_m < l.min_circle_radius_m || m.circle_radius_m > l.max_circle_radius_m) {
      return Range("circle_radius_m", m.circle_radius_m, l.min_circle_radius_m,
                   l.max_circle_radius_m, "m");
    }
    if (m.circle_laps < 1 || m.circle_laps > l.max_circle_laps) {
      return Range("circle_laps", m.circle_laps, 1, l.max_circle_laps, "");
    }
  } else if (m.pattern == "waypoints") {
    if (m.waypoints.empty()) return "waypoints mission without waypoints";
    if (static_cast<int>(m.waypoints.size()) > l.max_waypoints) {
      return "too many waypoints (" + Num(m.waypoints.size()) + ", at most " + Num(l.max_waypoints) + ")";
    }
    for (std::size_t i = 0; i < m.waypoints.size(); ++i) {
      const WaypointSpec& w = m.waypoints[i];
      const std::string name = "waypoint " + std::to_string(i);
      if (w.position_m.size() != 3) return name + ": position_m needs 3 values";
      for (double x : w.position_m) {
        if (!std::isfinite(x)) return name + ": position is not finite (NaN or infinity)";
      }
      if (!std::isfinite(w.speed_m_s) || !std::isfinite(w.hold_s)) {
        return name + ": speed or hold is not finite (NaN or infinity)";
      }
      if (std::hypot(w.position_m[0], w.position_m[1]) > l.max_field_m) {
        return name + ": farther than " + Num(l.max_field_m) + " m from take-off";
      }
      if (w.position_m[2] < l.min_altitude_m || w.position_m[2] > l.max_altitude_m) {
        return name + ": " + Range("height", w.position_m[2], l.min_altitude_m, l.max_altitude_m, "m");
      }
      if (w.speed_m_s > l.max_speed_m_s || (w.speed_m_s > 0 && w.speed_m_s < l.min_speed_m_s)) {
        return name + ": " + Range("speed_m_s", w.speed_m_s, l.min_speed_m_s, l.max_speed_m_s, "m/s");
      }
      if (w.hold_s < 0 || w.hold_s > l.max_hold_s) {
        return name + ": " + Range("hold_s", w.hold_s, 0, l.max_hold_s, "s");
      }
    }
  } else {
    return "unknown mission pattern '" + m.pattern + "' (lawnmower, circle, waypoints)";
  }
  return std::nullopt;
}

void AppendMissionTrajectory(const MissionSpec& m, const Eigen::Vector3d& start,
                             double accel_m_s2, Trajectory* trajectory) {
  Trajectory& t = *trajectory;
  const double a = accel_m_s2;
  Eigen::Vector3d at = start;
  auto line_to = [&](const Eigen::Vector3d& to, double speed) {
    t.AddLine(at, to, speed, a);
    at = to;
  };
  if (m.pattern == "lawnmower") {
    // Rows along x from the take-off point, stepping along +y; alternate directions.
    const int rows = static_cast<int>(std::floor(m.field_width_m / m.row_spacing_m + 1e-9)) + 1;
    for (int r = 0; r < rows; ++r) {
      const double y = start.y() + r * m.row_spacing_m;
      const double x0 = start.x() + (r % 2 == 0 ? 0.0 : m.field_length_m);
      const double x1 = start.x() + (r % 2 == 0 ? m.field_length_m : 0.0);
      line_to(Eigen::Vector3d(x0, y, m.altitude_m), m.speed_m_s);
      line_to(Eigen::Vector3d(x1, y, m.altitude_m), m.speed_m_s);
    }
  } else if (m.pattern == "circle") {
    const Eigen::Vector3d center(start.x(), start.y(), m.altitude_m);
    line_to(center + Eigen::Vector3d(m.circle_radius_m, 0, 0), m.speed_m_s);
    t.AddArc(center, m.circle_radius_m, 0.0, 2 * M_PI * m.circle_laps, m.speed_m_s, a);
  } else if (m.pattern == "waypoints") {
    for (const WaypointSpec& w : m.waypoints) {
      const Eigen::Vector3d p(w.position_m[0], w.position_m[1], w.position_m[2]);
      line_to(p, w.speed_m_s > 0 ? w.speed_m_s : m.speed_m_s);
      t.AddHold(p, w.hold_s);
    }
  }
  t.AddHold(at, 0.5);  // settle at the last point
}

}  // namespace evp::flight
