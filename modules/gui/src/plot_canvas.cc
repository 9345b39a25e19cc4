#include "evp/gui/plot_canvas.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace evp::gui {
namespace {

using mrpt::img::TColor;

const TColor kAxis(60, 60, 60);
const TColor kGrid(225, 225, 225);
const TColor kText(30, 30, 30);
const TColor kNote(200, 40, 20);
const TColor kBackground(255, 255, 255);
constexpr int kSmallW = 6;  // "6x13" glyph size
constexpr int kSmallH = 13;
constexpr int kTitleH = 15;  // "9x15B"

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
  // Widens a degenerate range and adds a margin.
  void Pad(double fraction, double min_span) {
    if (!valid()) {
      lo = 0;
      hi = 1;
    }
    double span = hi - lo;
    if (span < min_span) {
      const double mid = 0.5 * (lo + hi);
      lo = mid - 0.5 * min_span;
      hi = mid + 0.5 * min_span;
      span = min_span;
    }
    lo -= fraction * span;
    hi += fraction * span;
  }
};

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double t = first; t <= hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
    if (ticks.size() > 100) break;
  }
  return ticks;
}

std::string TickLabel(double value, double step) {
  int decimals = 0;
  if (step > 0 && step < 1) decimals = static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  decimals = std::clamp(decimals, 0, 6);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

void DrawPlot(mrpt::img::CImage& img, int x, int y, int w, int h, const PlotSpec& spec) {
  img.filledRectangle(x, y, x + w - 1, y + h - 1, kBackground);
  // Title and note.
  img.selectTextFont("9x15B");
  img.textOut(x + 8, y + 4, spec.title, kText);
  int top = y + 4 + kTitleH + 4;
  if (!spec.note.empty()) {
    img.selectTextFont("6x13");
    img.textOut(x + 8, top - 2, spec.note, kNote);
    top += kSmallH + 2;
  }
  // Plot area, leaving room for tick labels on the left and below.
  const int left = x + 12 + 6 * kSmallW;
  const int right = x + w - 12;
  const int bottom = y + h - 8 - 2 * kSmallH - 6;
  top += spec.y_label.empty() ? 4 : kSmallH + 6;
  if (right - left < 20 || bottom - top < 20) return;

  Range rx, ry;
  bool any = false;
  for (const auto& s : spec.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      rx.Add(s.x[i]);
      ry.Add(s.y[i]);
      any = true;
    }
  }
  if (spec.x_range) {
    rx.lo = spec.x_range->first;
    rx.hi = spec.x_range->second;
  } else {
    rx.Pad(0.02, 1e-3);
  }
  if (spec.y_range) {
    ry.lo = spec.y_range->first;
    ry.hi = spec.y_range->second;
  } else {
    if (spec.y_from_zero && ry.valid()) ry.lo = std::min(ry.lo, 0.0);
    ry.Pad(0.08, 1e-3);
    if (spec.y_from_zero && ry.lo < 0 && ry.valid()) ry.lo = std::max(ry.lo, 0.0);
  }
  if (spec.equal_aspect) {
    // Same metres per pixel on both axes: widen the tighter axis about its centre.
    const double sx = (rx.hi - rx.lo) / (right - left);
    const double sy = (ry.hi - ry.lo) / (bottom - top);
    const double s = std::max(sx, sy);
    const double cx = 0.5 * (rx.lo + rx.hi), cy = 0.5 * (ry.lo + ry.hi);
    rx.lo = cx - 0.5 * s * (right - left);
    rx.hi = cx + 0.5 * s * (right - left);
    ry.lo = cy - 0.5 * s * (bottom - top);
    ry.hi = cy + 0.5 * s * (bottom - top);
  }
  auto px = [&](double v) {
    return left + static_cast<int>(std::lround((v - rx.lo) / (rx.hi - rx.lo) * (right - left)));
  };
  auto py = [&](double v) {
    return bottom - static_cast<int>(std::lround((v - ry.lo) / (ry.hi - ry.lo) * (bottom - top)));
  };

  // Grid and ticks.
  img.selectTextFont("6x13");
  const auto xt = NiceTicks(rx.lo, rx.hi, std::max(2, (right - left) / 70));
  const auto yt = NiceTicks(ry.lo, ry.hi, std::max(2, (bottom - top) / 35));
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double t : xt) {
    const int X = px(t);
    img.line(X, top, X, bottom, kGrid);
    img.line(X, bottom, X, bottom + 4, kAxis);
    const std::string label = TickLabel(t, xstep);
    img.textOut(X - static_cast<int>(label.size()) * kSmallW / 2, bottom + 6, label, kText);
  }
  for (double t : yt) {
    const int Y = py(t);
    img.line(left, Y, right, Y, kGrid);
    img.line(left - 4, Y, left, Y, kAxis);
    const std::string label = TickLabel(t, ystep);
    img.textOut(left - 6 - static_cast<int>(label.size()) * kSmallW, Y - kSmallH / 2, label, kText);
  }
  img.rectangle(left, top, right, bottom, kAxis);
  // Axis labels: x centred below, y written vertically letter by letter on the left.
  img.textOut((left + right) / 2 - static_cast<int>(spec.x_label.size()) * kSmallW / 2,
              bottom + 6 + kSmallH + 2, spec.x_label, kText);
  if (!spec.y_label.empty()) {
    // The y label sits above the tick labels, left of the plot area.
    img.textOut(x + 8, top - kSmallH - 3, spec.y_label, kText);
  }

  if (!any) {
    img.textOut((left + right) / 2 - static_cast<int>(spec.empty_text.size()) * kSmallW / 2,
                (top + bottom) / 2 - kSmallH / 2, spec.empty_text, TColor(150, 150, 150));
    return;
  }
  // Data, clipped to the plot area by skipping segments with an end outside it.
  auto inside = [&](int X, int Y) { return X >= left && X <= right && Y >= top && Y <= bottom; };
  for (const auto& s : spec.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 1; i < n; ++i) {
      const int X0 = px(s.x[i - 1]), Y0 = py(s.y[i - 1]), X1 = px(s.x[i]), Y1 = py(s.y[i]);
      if (inside(X0, Y0) && inside(X1, Y1)) img.line(X0, Y0, X1, Y1, s.color, s.width);
    }
    if (n == 1) {
      const int X = px(s.x[0]), Y = py(s.y[0]);
      if (inside(X, Y)) img.filledRectangle(X - 1, Y - 1, X + 1, Y + 1, s.color);
    }
    if (s.mark_last && n > 0) {
      const int X = px(s.x[n - 1]), Y = py(s.y[n - 1]);
      if (inside(X, Y)) {
        img.filledRectangle(X - 3, Y - 3, X + 3, Y + 3, s.color);
        img.rectangle(X - 4, Y - 4, X + 4, Y + 4, kAxis);
      }
    }
  }
  // Legend, top-right inside the plot area.
  int ly = top + 5;
  std::size_t widest = 0;
  for (const auto& s : spec.series) widest = std::max(widest, s.label.size());
  const int lx = right - 8 - static_cast<int>(widest) * kSmallW - 22;
  for (const auto& s : spec.series) {
    if (s.label.empty()) continue;
    img.filledRectangle(lx - 4, ly - 2, right - 4, ly + kSmallH, kBackground);
    img.line(lx, ly + kSmallH / 2, lx + 16, ly + kSmallH / 2, s.color, std::max(2u, s.width));
    img.textOut(lx + 22, ly, s.label, kText);
    ly += kSmallH + 3;
  }
}

}  // namespace evp::gui
