#include "evp/gui/viewer_panels.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>

#include "evp/common/channels.h"
#include "evp/gui/mission_commands.h"
#include "evp/pose_t.hpp"
#include "evp/telemetry_t.hpp"

namespace evp::gui {
namespace {

using mrpt::img::TColor;

double Seconds(int64_t utime, int64_t t0) { return 1e-6 * static_cast<double>(utime - t0); }

std::string Printf(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Printf(const char* fmt, ...) {
  char buf[256];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

std::string ClockText(int64_t utime) {
  const std::time_t secs = static_cast<std::time_t>(utime / 1000000);
  std::tm tm{};
  localtime_r(&secs, &tm);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d:%02d:%02d.%d", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>((utime % 1000000) / 100000));
  return buf;
}

std::string UnalignedNote(const ViewerSnapshot& snap) {
  return snap.pose_metric ? std::string()
                          : std::string("estimate is up to scale (first-camera frame): UNALIGNED");
}

TColor TrackingColour(int state) {
  switch (state) {
    case evp::pose_t::STATE_OK:
      return style::kGood;
    case evp::pose_t::STATE_RELOCALIZED:
    case evp::pose_t::STATE_INITIALIZING:
      return style::kWarn;
    case evp::pose_t::STATE_LOST:
      return style::kBad;
    default:
      return style::kPanelDim;
  }
}

TColor EventColour(const LinkEvent& e) {
  switch (e.kind) {
    case LinkEvent::Kind::kLinkLost:
    case LinkEvent::Kind::kAckRefused:
    case LinkEvent::Kind::kRejects:
    case LinkEvent::Kind::kNodeMessage:
      return style::kBad;
    case LinkEvent::Kind::kLinkBack:
    case LinkEvent::Kind::kAckAccepted:
      return style::kGood;
    case LinkEvent::Kind::kCommandSent:
      return TColor(120, 190, 255);
    case LinkEvent::Kind::kTrackingChange:
    case LinkEvent::Kind::kReset:
      return style::kWarn;
    default:
      return style::kPanelText;
  }
}

}  // namespace

PlotSpec TopViewPlot(const ViewerSnapshot& snap) {
  PlotSpec p;
  p.title = "Top view XY [m]: estimate vs ground truth";
  p.x_label = "x east [m]";
  p.y_label = "y north [m]";
  p.equal_aspect = true;
  p.note = UnalignedNote(snap);
  PlotSeries truth, est;
  truth.color = style::kTruth;
  truth.label = "ground truth";
  truth.width = 2;
  truth.mark_last = true;
  for (const auto& t : snap.truth) {
    truth.x.push_back(t.position_m[0]);
    truth.y.push_back(t.position_m[1]);
  }
  est.color = style::kEstimate;
  est.label = "estimate";
  est.width = 2;
  est.mark_last = true;
  for (const auto& e : snap.estimate) {
    est.x.push_back(e.position_m[0]);
    est.y.push_back(e.position_m[1]);
  }
  p.series = {truth, est};
  return p;
}

PlotSpec AxisPlot(const ViewerSnapshot& snap, int axis) {
  static const char* kNames[] = {"x", "y", "z"};
  PlotSpec p;
  p.title = std::string(kNames[axis]) + " [m] vs time";
  p.x_label = axis == 2 ? "time [s]" : "";
  PlotSeries truth, est;
  truth.color = style::kTruth;
  truth.width = 2;
  est.color = style::kEstimate;
  est.width = 2;
  for (const auto& t : snap.truth) {
    truth.x.push_back(Seconds(t.utime, snap.t0_utime));
    truth.y.push_back(t.position_m[axis]);
  }
  for (const auto& e : snap.estimate) {
    est.x.push_back(Seconds(e.utime, snap.t0_utime));
    est.y.push_back(e.position_m[axis]);
  }
  p.series = {truth, est};
  return p;
}

PlotSpec ErrorPlot(const ViewerSnapshot& snap) {
  PlotSpec p;
  p.title = "Error [m]";
  if (!snap.errors.empty()) {
    double sq = 0.0, mx = 0.0;
    for (const auto& e : snap.errors) {
      sq += e.error_m * e.error_m;
      mx = std::max(mx, e.error_m);
    }
    p.title += Printf("   now %.2f   rms %.2f   max %.2f", snap.errors.back().error_m,
                      std::sqrt(sq / snap.errors.size()), mx);
  }
  p.x_label = "time [s]";
  p.y_from_zero = true;
  p.note = UnalignedNote(snap);
  p.empty_text = "waiting for POSE and GROUND_TRUTH";
  PlotSeries err;
  err.color = style::kError;
  err.width = 2;
  for (const auto& e : snap.errors) {
    err.x.push_back(Seconds(e.utime, snap.t0_utime));
    err.y.push_back(e.error_m);
  }
  p.series = {err};
  return p;
}

mrpt::img::CImage DrawPlotsPanel(const ViewerSnapshot& snap, int width, int height) {
  mrpt::img::CImage img(width, height, mrpt::img::CH_RGB);
  img.filledRectangle(0, 0, width - 1, height - 1, TColor(255, 255, 255));
  const int h_top = static_cast<int>(height * 0.37);
  const int h_axis = static_cast<int>(height * 0.15);
  const int h_err = height - h_top - 3 * h_axis;
  int y = 0;
  DrawPlot(img, 0, y, width, h_top, TopViewPlot(snap));
  y += h_top;
  // Share one time range across the X/Y/Z and error plots.
  PlotSpec axes[3] = {AxisPlot(snap, 0), AxisPlot(snap, 1), AxisPlot(snap, 2)};
  PlotSpec err = ErrorPlot(snap);
  double t_lo = 1e300, t_hi = -1e300;
  for (const auto* spec : {&axes[0], &err}) {
    for (const auto& s : spec->series) {
      if (s.x.empty()) continue;
      t_lo = std::min(t_lo, s.x.front());
      t_hi = std::max(t_hi, s.x.back());
    }
  }
  if (t_hi > t_lo) {
    for (auto& a : axes) a.x_range = std::make_pair(t_lo, t_hi);
    err.x_range = std::make_pair(t_lo, t_hi);
  }
  for (int a = 0; a < 3; ++a) {
    DrawPlot(img, 0, y, width, h_axis, axes[a]);
    y += h_axis;
  }
  DrawPlot(img, 0, y, width, h_err, err);
  // Thin separators between the plots.
  for (int yy : {h_top, h_top + 3 * h_axis}) img.line(0, yy, width - 1, yy, TColor(200, 200, 200));
  img.line(0, 0, 0, height - 1, TColor(90, 90, 100));
  return img;
}

mrpt::img::CImage DrawStatusPanel(const ViewerSnapshot& snap, int width, int height,
                                  const std::string& title) {
  mrpt::img::CImage img(width, height, mrpt::img::CH_RGB);
  img.filledRectangle(0, 0, width - 1, height - 1, style::kPanelBg);
  img.line(0, 0, width - 1, 0, TColor(70, 74, 90));
  const int col2 = std::max(330, width * 50 / 100);
  const int line_h = 17;
  int y = 8;
  auto text = [&](int x, const std::string& s, const TColor& c, const char* font = "9x15") {
    img.selectTextFont(font);
    img.textOut(x, y, s, c);
  };
  auto row = [&](const std::string& label, const std::string& value, const TColor& c) {
    text(12, label, style::kPanelDim);
    text(12 + 10 * 9, value, c);
    y += line_h;
  };

  text(12, title, style::kPanelText, "9x15B");
  y += line_h + 4;
  row("tracking", TrackingStateName(snap.tracking_state), TrackingColour(snap.tracking_state));
  row("features", Printf("%d    resets %d", snap.tracked_features, snap.reset_counter),
      snap.reset_counter > 0 ? style::kWarn : style::kPanelText);
  row("map",
      Printf("%d keyframes  %d points", snap.num_keyframes,
             std::max(snap.num_map_points, snap.map_total_points)),
      style::kPanelText);
  row("timing", Printf("track %.1f ms  pose %.1f ms", snap.track_ms, snap.processing_ms),
      style::kPanelText);
  if (snap.has_telemetry) {
    row("mission",
        Printf("%s  on %s  est %s", MissionStateName(snap.mission_state),
               PositionSourceName(snap.position_source), snap.estimation_enabled ? "ON" : "off"),
        snap.mission_state == evp::telemetry_t::MISSION_FAILSAFE ? style::kBad : style::kPanelText);
    const char* gps = snap.gps_fix == evp::telemetry_t::GPS_3D       ? "3D"
                      : snap.gps_fix == evp::telemetry_t::GPS_2D     ? "2D"
                      : snap.gps_fix == evp::telemetry_t::GPS_DENIED ? "DENIED"
                                                                     : "none";
    row("drone", Printf("gps %s  battery %.1f V", gps, snap.battery_v), style::kPanelText);
    row("pose age", Printf("%.2f s at the drone", snap.pose_age_s),
        snap.pose_age_s > 0.5f || snap.pose_age_s < 0 ? style::kWarn : style::kPanelText);
  } else {
    row("mission", "no TELEMETRY yet", style::kPanelDim);
  }
  // Rates, two channels a line.
  y += 3;
  static const char* kOrder[] = {channels::kImage,       channels::kPose,    channels::kTelemetry,
                                 channels::kGroundTruth, channels::kSlamMap, channels::kSlamStatus,
                                 channels::kStatus};
  int i = 0;
  const int half = (col2 - 24) / 2;
  for (const char* name : kOrder) {
    auto it = snap.channels.find(name);
    std::string value = "-";
    TColor c = style::kPanelDim;
    if (it != snap.channels.end()) {
      value = Printf("%.1f Hz", it->second.rate_hz);
      c = it->second.lost ? style::kBad : style::kPanelText;
      if (it->second.lost) value = "LOST";
    }
    const int x = 12 + (i % 2) * half;
    text(x, name, style::kPanelDim, "6x13");
    text(x + 13 * 6, value, c, "6x13");
    if (i % 2 == 1) y += 14;
    ++i;
  }

  // Right column: the newest link events, newest at the bottom.
  img.line(col2 - 12, 8, col2 - 12, height - 8, TColor(70, 74, 90));
  y = 8;
  text(col2, "Link events", style::kPanelText, "9x15B");
  if (snap.last_command_id > 0) {
    text(col2 + 130, Printf("last command #%lld", static_cast<long long>(snap.last_command_id)),
         style::kPanelDim, "6x13");
  }
  y += line_h + 4;
  const int rows = std::max(1, (height - y - 8) / 15);
  const int first = std::max(0, static_cast<int>(snap.events.size()) - rows);
  const int chars = std::max(10, (width - col2 - 12) / 6 - 11);
  for (int k = first; k < static_cast<int>(snap.events.size()); ++k) {
    const LinkEvent& e = snap.events[k];
    std::string t = e.text;
    if (static_cast<int>(t.size()) > chars) t = t.substr(0, chars - 3) + "...";
    text(col2, ClockText(e.recv_utime), style::kPanelDim, "6x13");
    text(col2 + 11 * 6, t, EventColour(e), "6x13");
    y += 15;
  }
  if (snap.events.empty()) text(col2, "no messages yet", style::kPanelDim, "6x13");
  return img;
}

}  // namespace evp::gui
