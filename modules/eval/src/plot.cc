#include "evp/eval/plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#ifdef EVP_HAVE_FREETYPE
#include <opencv2/freetype.hpp>
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace evp::eval {

namespace {

const cv::Scalar kInk(40, 40, 40), kGrid(228, 228, 228), kFrame(120, 120, 120),
    kWhite(255, 255, 255);
const cv::Scalar kGtColor(60, 60, 60), kEstColor(180, 119, 31), kErrColor(40, 39, 214),
    kRotColor(44, 160, 44);

// Text with a TrueType font when OpenCV's freetype module and DejaVu Sans are available,
// otherwise OpenCV's Hershey font.
class TextPainter {
 public:
  static TextPainter& Get() {
    static TextPainter painter;
    return painter;
  }
  // h_align: -1 left, 0 centre, 1 right of `at`; v_align: -1 top, 0 middle, 1 bottom.
  void Draw(cv::Mat& img, const std::string& s, cv::Point at, int height, const cv::Scalar& color,
            int h_align = -1, int v_align = 1, bool bold = false) {
    const cv::Size size = Measure(s, height, bold);
    const int x = at.x - (h_align + 1) * size.width / 2;
    const int y_top = at.y - (v_align + 1) * size.height / 2;
#ifdef EVP_HAVE_FREETYPE
    cv::Ptr<cv::freetype::FreeType2> f = bold && bold_ ? bold_ : regular_;
    if (f) {
      f->putText(img, s, cv::Point(x, y_top + size.height), height, color, -1, cv::LINE_AA, true);
      return;
    }
#endif
    const double scale = height / 22.0;
    cv::putText(img, s, cv::Point(x, y_top + size.height), cv::FONT_HERSHEY_SIMPLEX, scale, color,
                bold ? 2 : 1, cv::LINE_AA);
  }
  cv::Size Measure(const std::string& s, int height, bool bold = false) {
    int baseline = 0;
#ifdef EVP_HAVE_FREETYPE
    cv::Ptr<cv::freetype::FreeType2> f = bold && bold_ ? bold_ : regular_;
    if (f) {
      cv::Size sz = f->getTextSize(s, height, -1, &baseline);
      return cv::Size(sz.width, int(height * 0.75));  // cap height, for alignment
    }
#endif
    const cv::Size sz =
        cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, height / 22.0, bold ? 2 : 1, &baseline);
    return sz;
  }

 private:
  TextPainter() {
#ifdef EVP_HAVE_FREETYPE
    auto load = [](const char* path) -> cv::Ptr<cv::freetype::FreeType2> {
      if (!std::filesystem::exists(path)) return nullptr;
      try {
        cv::Ptr<cv::freetype::FreeType2> f = cv::freetype::createFreeType2();
        f->loadFontData(path, 0);
        return f;
      } catch (const cv::Exception&) {
        return nullptr;
      }
    };
    regular_ = load("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf");
    bold_ = load("/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf");
#endif
  }
#ifdef EVP_HAVE_FREETYPE
  cv::Ptr<cv::freetype::FreeType2> regular_, bold_;
#endif
};

std::string FormatTick(double v, double step) {
  const int decimals = std::max(0, int(-std::floor(std::log10(step) + 1e-9)));
  char buf[64];
  if (std::abs(v) < step * 1e-6) v = 0.0;
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

void VerticalText(cv::Mat& img, const std::string& s, cv::Point centre, int height,
                  const cv::Scalar& color) {
  TextPainter& tp = TextPainter::Get();
  const cv::Size sz = tp.Measure(s, height);
  cv::Mat patch(sz.height + height / 2 + 4, sz.width + 4, img.type(), kWhite);
  tp.Draw(patch, s, cv::Point(2, 2), height, color, -1, -1);
  cv::Mat rotated;
  cv::rotate(patch, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect r(centre.x - rotated.cols / 2, centre.y - rotated.rows / 2, rotated.cols, rotated.rows);
  r &= cv::Rect(0, 0, img.cols, img.rows);
  rotated(cv::Rect(0, 0, r.width, r.height)).copyTo(img(r));
}

struct Range {
  double lo = 0, hi = 1;
};

Range DataRange(const PlotPanel& p, bool x) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& s : p.series)
    for (double v : x ? s.x : s.y)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  if (!std::isfinite(lo)) return {0.0, 1.0};
  double span = hi - lo;
  if (span < 1e-9 * std::max(1.0, std::abs(hi))) {
    const double pad = std::max(0.5, std::abs(hi) * 0.05);
    return {lo - pad, hi + pad};
  }
  return {lo - 0.04 * span, hi + 0.04 * span};
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double step = (norm < 1.5 ? 1.0 : norm < 3.0 ? 2.0 : norm < 7.0 ? 5.0 : 10.0) * mag;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

void DrawPanel(cv::Mat* canvas, const cv::Rect& area, const PlotPanel& panel) {
  TextPainter& tp = TextPainter::Get();
  cv::Mat& img = *canvas;
  const int font = 15, title_font = 17;
  const cv::Rect plot(area.x + 78, area.y + 34, area.width - 78 - 16, area.height - 34 - 52);
  Range xr = DataRange(panel, true), yr = DataRange(panel, false);
  if (panel.y_from_zero) {
    double hi = 0.0;
    for (const auto& s : panel.series)
      for (double v : s.y)
        if (std::isfinite(v)) hi = std::max(hi, v);
    yr = {0.0, hi > 1e-12 ? 1.05 * hi : 1.0};
  }
  if (panel.equal_aspect) {
    const double sx = (xr.hi - xr.lo) / plot.width, sy = (yr.hi - yr.lo) / plot.height;
    const double s = std::max(sx, sy);
    const double cx = 0.5 * (xr.lo + xr.hi), cy = 0.5 * (yr.lo + yr.hi);
    xr = {cx - 0.5 * s * plot.width, cx + 0.5 * s * plot.width};
    yr = {cy - 0.5 * s * plot.height, cy + 0.5 * s * plot.height};
  }
  auto px = [&](double x, double y) {
    return cv::Point2d((x - xr.lo) / (xr.hi - xr.lo) * plot.width,
                       (yr.hi - y) / (yr.hi - yr.lo) * plot.height);
  };
  // Grid and tick labels.
  const std::vector<double> xt = NiceTicks(xr.lo, xr.hi, std::max(3, plot.width / 110));
  const std::vector<double> yt = NiceTicks(yr.lo, yr.hi, std::max(3, plot.height / 45));
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0,
               ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double t : xt) {
    const int x = plot.x + int(std::lround(px(t, 0).x));
    cv::line(img, {x, plot.y}, {x, plot.y + plot.height}, kGrid, 1);
    cv::line(img, {x, plot.y + plot.height}, {x, plot.y + plot.height + 5}, kFrame, 1);
    tp.Draw(img, FormatTick(t, xstep), {x, plot.y + plot.height + 9}, font, kInk, 0, -1);
  }
  for (double t : yt) {
    const int y = plot.y + int(std::lround(px(0, t).y));
    cv::line(img, {plot.x, y}, {plot.x + plot.width, y}, kGrid, 1);
    cv::line(img, {plot.x - 5, y}, {plot.x, y}, kFrame, 1);
    tp.Draw(img, FormatTick(t, ystep), {plot.x - 9, y}, font, kInk, 1, 0);
  }
  // Series, clipped to the plot area.
  cv::Mat roi = img(plot);
  constexpr int kShift = 4;
  for (const auto& s : panel.series) {
    std::vector<cv::Point> pts;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      const cv::Point2d p = px(s.x[i], s.y[i]);
      pts.emplace_back(int(std::lround(p.x * (1 << kShift))),
                       int(std::lround(p.y * (1 << kShift))));
    }
    if (pts.size() >= 2) {
      cv::polylines(roi, pts, false, s.color, s.thickness, cv::LINE_AA, kShift);
    }
    if (s.mark_start && !pts.empty()) {
      cv::circle(roi, pts.front(), 6 << kShift, s.color, 2, cv::LINE_AA, kShift);
    }
  }
  cv::rectangle(img, plot, kFrame, 1);
  // Title and axis labels.
  tp.Draw(img, panel.title, {plot.x + plot.width / 2, area.y + 8}, title_font, kInk, 0, -1, true);
  tp.Draw(img, panel.x_label, {plot.x + plot.width / 2, plot.y + plot.height + 32}, font, kInk, 0,
          -1);
  VerticalText(img, panel.y_label, {area.x + 14, plot.y + plot.height / 2}, font, kInk);
  // Legend inside the plot, in the corner that hides the fewest data points.
  int entries = 0, width = 0;
  for (const auto& s : panel.series)
    if (!s.label.empty()) {
      ++entries;
      width = std::max(width, tp.Measure(s.label, font).width);
    }
  if (entries > 0) {
    const int row = 22;
    const cv::Size size(width + 70, entries * row + 8);
    const cv::Point corners[4] = {
        {plot.x + plot.width - size.width - 8, plot.y + 8},
        {plot.x + 8, plot.y + 8},
        {plot.x + plot.width - size.width - 8, plot.y + plot.height - size.height - 8},
        {plot.x + 8, plot.y + plot.height - size.height - 8}};
    cv::Rect box;
    long best = -1;
    for (const cv::Point& c : corners) {
      const cv::Rect candidate(c, size);
      long hidden = 0;
      for (const auto& s : panel.series)
        for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
          const cv::Point2d p = px(s.x[i], s.y[i]);
          if (candidate.contains(cv::Point(plot.x + int(p.x), plot.y + int(p.y)))) ++hidden;
        }
      if (best < 0 || hidden < best) {
        best = hidden;
        box = candidate;
      }
    }
    cv::rectangle(img, box, kWhite, cv::FILLED);
    cv::rectangle(img, box, cv::Scalar(200, 200, 200), 1);
    int k = 0;
    for (const auto& s : panel.series) {
      if (s.label.empty()) continue;
      const int y = box.y + 4 + k * row + row / 2;
      cv::line(img, {box.x + 8, y}, {box.x + 36, y}, s.color, s.thickness + 1, cv::LINE_AA);
      tp.Draw(img, s.label, {box.x + 44, y}, font, kInk, -1, 0);
      ++k;
    }
  }
}

namespace {

PlotSeries Series(const std::vector<double>& x, const std::vector<double>& y, cv::Scalar color,
                  const std::string& label, int thickness = 2) {
  PlotSeries s;
  s.x = x;
  s.y = y;
  s.color = color;
  s.label = label;
  s.thickness = thickness;
  return s;
}

void Header(cv::Mat& img, const std::string& title, const std::string& summary) {
  TextPainter& tp = TextPainter::Get();
  tp.Draw(img, title, {24, 14}, 21, kInk, -1, -1, true);
  tp.Draw(img, summary, {24, 44}, 16, cv::Scalar(90, 90, 90), -1, -1);
}

}  // namespace

cv::Mat RenderAteFigure(const AteResult& r, const std::string& title, const std::string& plane) {
  int a0 = 0, a1 = 1;
  if (plane == "xz") {
    a1 = 2;
  } else if (plane == "yz") {
    a0 = 1;
    a1 = 2;
  } else if (plane != "xy") {
    throw EvalError("plot plane must be xy, xz or yz, not '" + plane + "'");
  }
  const char* axis_names[3] = {"x", "y", "z"};
  cv::Mat img(1100, 1700, CV_8UC3, kWhite);
  char summary[512];
  std::snprintf(summary, sizeof(summary),
                "ATE RMSE %.4g m   mean %.4g m   median %.4g m   max %.4g m   |   alignment %s, "
                "scale %.5g   |   %zu pairs, %.1f s, ground-truth path %.2f m",
                r.error_m.rmse, r.error_m.mean, r.error_m.median, r.error_m.max,
                AlignmentName(r.align).c_str(), r.gt_from_est.scale, r.error_m.count, r.duration_s,
                r.gt_length_m);
  Header(img, title, summary);
  const double t0 = r.t_s.empty() ? 0.0 : r.t_s.front();
  std::vector<double> t, gx, gy, gz, ex, ey, ez;
  for (std::size_t i = 0; i < r.t_s.size(); ++i) {
    t.push_back(r.t_s[i] - t0);
    gx.push_back(r.gt_m[i].x());
    gy.push_back(r.gt_m[i].y());
    gz.push_back(r.gt_m[i].z());
    ex.push_back(r.est_aligned_m[i].x());
    ey.push_back(r.est_aligned_m[i].y());
    ez.push_back(r.est_aligned_m[i].z());
  }
  const std::string est_label = r.align == Alignment::kNone
                                    ? "estimate"
                                    : "estimate (" + AlignmentName(r.align) + " aligned)";
  PlotPanel xy;
  const std::vector<double>* gp[3] = {&gx, &gy, &gz};
  const std::vector<double>* ep[3] = {&ex, &ey, &ez};
  xy.title = plane == "xy" ? "Trajectory, top-down (x-y)" : "Trajectory, " + plane + " plane";
  xy.x_label = std::string(axis_names[a0]) + " [m]";
  xy.y_label = std::string(axis_names[a1]) + " [m]";
  xy.equal_aspect = true;
  xy.series.push_back(Series(*gp[a0], *gp[a1], kGtColor, "ground truth", 3));
  xy.series.push_back(Series(*ep[a0], *ep[a1], kEstColor, est_label, 2));
  xy.series[0].mark_start = true;
  DrawPanel(&img, cv::Rect(10, 80, 800, 700), xy);

  const char* names[3] = {"x", "y", "z"};
  const std::vector<double>* gs[3] = {&gx, &gy, &gz};
  const std::vector<double>* es[3] = {&ex, &ey, &ez};
  for (int k = 0; k < 3; ++k) {
    PlotPanel p;
    p.title = std::string("Position ") + names[k] + " against time";
    p.x_label = "time [s]";
    p.y_label = std::string(names[k]) + " [m]";
    p.series.push_back(Series(t, *gs[k], kGtColor, k == 0 ? "ground truth" : "", 3));
    p.series.push_back(Series(t, *es[k], kEstColor, k == 0 ? "estimate" : "", 2));
    DrawPanel(&img, cv::Rect(830, 80 + k * 234, 860, 234), p);
  }
  PlotPanel e;
  e.title = "Position error against time";
  e.x_label = "time [s]";
  e.y_label = "error [m]";
  e.y_from_zero = true;
  e.series.push_back(Series(t, r.errors_m, kErrColor, "|ground truth - estimate|", 2));
  e.series.push_back(Series({t.empty() ? 0.0 : t.front(), t.empty() ? 1.0 : t.back()},
                            {r.error_m.rmse, r.error_m.rmse}, cv::Scalar(150, 150, 150), "RMSE",
                            1));
  DrawPanel(&img, cv::Rect(10, 800, 1680, 290), e);
  return img;
}

cv::Mat RenderRpeFigure(const RpeResult& r, const std::string& title) {
  cv::Mat img(900, 1500, CV_8UC3, kWhite);
  char summary[512];
  std::snprintf(summary, sizeof(summary),
                "delta %g %s   |   translation RMSE %.4g m, %.4g %%   |   rotation RMSE %.4g deg, "
                "%.4g deg/m   |   %zu segments, scale %.5g",
                r.options.delta, DeltaUnitName(r.options.unit).c_str(), r.trans_m.rmse,
                r.trans_percent, r.rot_deg.rmse, r.rot_deg_per_m, r.trans_m.count, r.scale);
  Header(img, title, summary);
  const double t0 = r.t_s.empty() ? 0.0 : r.t_s.front();
  std::vector<double> t;
  for (double x : r.t_s) t.push_back(x - t0);
  PlotPanel a;
  a.title = "Relative translation error per segment";
  a.x_label = "segment start time [s]";
  a.y_label = "translation error [m]";
  a.y_from_zero = true;
  a.series.push_back(Series(t, r.trans_errors_m, kErrColor, "translation", 2));
  DrawPanel(&img, cv::Rect(10, 80, 1480, 400), a);
  PlotPanel b;
  b.title = "Relative rotation error per segment";
  b.x_label = "segment start time [s]";
  b.y_label = "rotation error [deg]";
  b.y_from_zero = true;
  b.series.push_back(Series(t, r.rot_errors_deg, kRotColor, "rotation", 2));
  DrawPanel(&img, cv::Rect(10, 490, 1480, 400), b);
  return img;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw EvalError(path + ": cannot write the PNG");
}

}  // namespace evp::eval
