#pragma once
/// Minimal 2D line plots drawn into an mrpt::img::CImage: axes with "nice" ticks, grid, title,
/// axis labels, legend, optional equal aspect. Pure raster drawing, no OpenGL, no window.

#include <mrpt/img/CImage.h>
#include <mrpt/img/TColor.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace evp::gui {

/// One polyline (and optionally a marker on its last point).
struct PlotSeries {
  std::vector<double> x;
  std::vector<double> y;
  mrpt::img::TColor color{0, 0, 0};
  std::string label;       ///< legend entry; "" = not in the legend
  unsigned int width = 1;  ///< line width, pixels
  bool mark_last = false;  ///< draw a marker on the last point
};

/// A plot: data and decorations.
struct PlotSpec {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<PlotSeries> series;
  bool equal_aspect = false;                         ///< same scale on both axes (maps)
  std::optional<std::pair<double, double>> x_range;  ///< fixed x range, else from the data
  std::optional<std::pair<double, double>> y_range;  ///< fixed y range, else from the data
  bool y_from_zero = false;                          ///< include y = 0 in the automatic range
  std::string note;                                  ///< a warning line under the title ("" none)
  std::string empty_text = "waiting for data";       ///< shown when there is nothing to draw
};

/// Tick positions covering [lo, hi] with about `target` steps of 1, 2 or 5 x 10^k.
std::vector<double> NiceTicks(double lo, double hi, int target = 5);

/// A tick label: the shortest fixed-point text for `value` given the tick `step`.
std::string TickLabel(double value, double step);

/// Draws `spec` into the rectangle (x, y, w, h) of `img` (pixels, origin top-left).
void DrawPlot(mrpt::img::CImage& img, int x, int y, int w, int h, const PlotSpec& spec);

}  // namespace evp::gui
