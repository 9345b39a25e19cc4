#pragma once
/// The viewer's 2D panels drawn from a snapshot into images (no OpenGL): the plot column (top
/// view XY estimate vs truth, X/Y/Z against time, error against time) and the status panel
/// (tracking, counters, rates, telemetry, last link events, key legend).

#include <mrpt/img/CImage.h>
#include <mrpt/img/TColor.h>

#include <string>

#include "evp/gui/plot_canvas.h"
#include "evp/gui/viewer_snapshot.h"

namespace evp::gui {

/// Colours shared by the 3D scene and the panels.
namespace style {
inline const mrpt::img::TColor kEstimate(255, 120, 0);  ///< estimated trajectory (orange)
inline const mrpt::img::TColor kTruth(30, 110, 230);    ///< ground truth (blue)
inline const mrpt::img::TColor kTruth3d(70, 160, 255);  ///< ground truth on the dark scene
inline const mrpt::img::TColor kError(200, 30, 60);     ///< error plot (crimson)
inline const mrpt::img::TColor kPanelBg(28, 30, 38);    ///< status panel background
inline const mrpt::img::TColor kPanelText(225, 228, 235);
inline const mrpt::img::TColor kPanelDim(140, 146, 160);
inline const mrpt::img::TColor kGood(90, 210, 110);
inline const mrpt::img::TColor kWarn(250, 190, 60);
inline const mrpt::img::TColor kBad(250, 80, 80);
}  // namespace style

/// The three plots of the right-hand column, `width` x `height` pixels.
mrpt::img::CImage DrawPlotsPanel(const ViewerSnapshot& snap, int width, int height);

/// The status and link-event panel, `width` x `height` pixels. `title` heads it (vehicle id).
mrpt::img::CImage DrawStatusPanel(const ViewerSnapshot& snap, int width, int height,
                                  const std::string& title);

/// The plot specifications themselves (for tests and for other front ends).
PlotSpec TopViewPlot(const ViewerSnapshot& snap);
PlotSpec AxisPlot(const ViewerSnapshot& snap, int axis);  ///< axis 0 = X, 1 = Y, 2 = Z
PlotSpec ErrorPlot(const ViewerSnapshot& snap);

}  // namespace evp::gui
