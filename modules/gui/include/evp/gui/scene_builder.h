#pragma once
/// Builds the viewer's whole MRPT scene from a snapshot: the 3D view (ground grid, estimated and
/// true trajectories, current camera frustum and axes, keyframes, map points) in the "main"
/// viewport, the plot column and the status panel as image viewports. Runs outside any lock:
/// the caller swaps the finished scene into the window (house style).

#include <mrpt/opengl/COpenGLScene.h>

#include <array>
#include <string>

#include "evp/common/options.h"
#include "evp/gui/viewer_snapshot.h"

namespace evp::gui {

/// Window size and layout.
struct WindowOptions {
  int width = 1280;              ///< window (and snapshot) width, pixels
  int height = 800;              ///< window (and snapshot) height, pixels
  double render_rate_hz = 15.0;  ///< scene rebuilds per second
  double plots_width = 0.38;     ///< right-hand plot column, fraction of the width
  double status_height = 0.30;   ///< status panel under the 3D view, fraction of the height
  double point_size_px = 2.0;    ///< map point size, pixels

  template <class V>
  void Fields(V& v) {
    v("width", width, "px");
    v("height", height, "px");
    v("render_rate_hz", render_rate_hz, "Hz");
    v("plots_width", plots_width, "fraction");
    v("status_height", status_height, "fraction");
    v("point_size_px", point_size_px, "px");
  }
  void Check() const;
};

/// Where the 3D camera looks: a point and a distance that fit the drawn data.
struct ViewFit {
  std::array<double, 3> target_m{0, 0, 0};
  double distance_m = 30.0;
  double azimuth_deg = -60.0;
  double elevation_deg = 35.0;
};

/// A view that frames every trajectory, keyframe and map point of `snap`.
ViewFit FitView(const ViewerSnapshot& snap);

/// See the file comment. Any thread; holds no state between calls but its options.
class SceneBuilder {
 public:
  SceneBuilder(const WindowOptions& options, std::string title)
      : options_(options), title_(std::move(title)) {}

  /// A new scene for `snap`. The panels are drawn at `width` x `height` (the current window
  /// size, pixels).
  mrpt::opengl::COpenGLScene::Ptr Build(const ViewerSnapshot& snap, int width, int height) const;

 private:
  WindowOptions options_;
  std::string title_;
};

}  // namespace evp::gui
