#pragma once
/// Publication-style line plots drawn with OpenCV (axes, ticks, grid, labels, legend), and the
/// ATE / RPE figures evp-eval writes as PNG.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "evp/eval/metrics.h"

namespace evp::eval {

/// One line of a plot.
struct PlotSeries {
  std::vector<double> x, y;
  cv::Scalar color = cv::Scalar(180, 119, 31);  ///< BGR
  std::string label;                            ///< legend entry; "" = not in the legend
  int thickness = 2;                            ///< px
  bool mark_start = false;                      ///< draw a circle at the first point
};

/// One set of axes.
struct PlotPanel {
  std::string title, x_label, y_label;
  bool equal_aspect = false;  ///< same scale on both axes (maps, top-down views)
  bool y_from_zero = false;   ///< y axis starts at 0 (errors, which are never negative)
  std::vector<PlotSeries> series;
};

/// Draws `panel` into `area` of a white 8-bit BGR canvas.
void DrawPanel(cv::Mat* canvas, const cv::Rect& area, const PlotPanel& panel);

/// Ticks for [lo, hi]: multiples of 1, 2 or 5 x 10^k, about `target` of them.
std::vector<double> NiceTicks(double lo, double hi, int target);

/// The ATE figure: top-down XY of ground truth and aligned estimate, X/Y/Z against time, and the
/// error against time, with the figures in a header. `title` names the run; `plane` (xy, xz or
/// yz) picks the axes of the map view: xy is top-down in ENU, xz suits KITTI's camera frame.
cv::Mat RenderAteFigure(const AteResult& result, const std::string& title,
                        const std::string& plane = "xy");

/// The RPE figure: translation and rotation error of each segment against its start time.
cv::Mat RenderRpeFigure(const RpeResult& result, const std::string& title);

/// Writes a PNG; EvalError if it cannot be written.
void WritePng(const std::string& path, const cv::Mat& image);

}  // namespace evp::eval
