#include "evp/gui/scene_builder.h"

#include <mrpt/opengl/CGridPlaneXY.h>
#include <mrpt/opengl/COpenGLViewport.h>
#include <mrpt/opengl/CPointCloud.h>
#include <mrpt/opengl/CSetOfLines.h>
#include <mrpt/opengl/stock_objects.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "evp/gui/mission_commands.h"
#include "evp/gui/viewer_panels.h"

namespace evp::gui {
namespace {

using mrpt::opengl::CSetOfLines;

mrpt::img::TColorf Colourf(const mrpt::img::TColor& c, float alpha = 1.0f) {
  return {c.R / 255.0f, c.G / 255.0f, c.B / 255.0f, alpha};
}

struct Box {
  double lo[3] = {1e300, 1e300, 1e300};
  double hi[3] = {-1e300, -1e300, -1e300};
  bool valid = false;
  void Add(double x, double y, double z) {
    const double p[3] = {x, y, z};
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(p[i])) return;
    }
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], p[i]);
      hi[i] = std::max(hi[i], p[i]);
    }
    valid = true;
  }
};

Box Extent(const ViewerSnapshot& snap, bool with_points) {
  Box b;
  for (const auto& p : snap.estimate) b.Add(p.position_m[0], p.position_m[1], p.position_m[2]);
  for (const auto& p : snap.truth) b.Add(p.position_m[0], p.position_m[1], p.position_m[2]);
  for (const auto& k : snap.keyframes) b.Add(k.position_m[0], k.position_m[1], k.position_m[2]);
  if (with_points) {
    for (const auto& p : snap.map_points) b.Add(p[0], p[1], p[2]);
  }
  return b;
}

// Camera-frame point (x right, y down, z optical) to the world.
std::array<double, 3> ToWorld(const CameraPose& c, double x, double y, double z) {
  const auto& R = c.world_from_camera_r;
  return {R[0] * x + R[1] * y + R[2] * z + c.position_m[0],
          R[3] * x + R[4] * y + R[5] * z + c.position_m[1],
          R[6] * x + R[7] * y + R[8] * z + c.position_m[2]};
}

// A camera pyramid of depth `d` (apex at the centre, image rectangle at z = d) and a marker
// on the image top edge so the heading is visible.
void AddFrustum(CSetOfLines& lines, const CameraPose& c, double d) {
  const double a = 0.8 * d, b = 0.5 * d;
  const auto o = ToWorld(c, 0, 0, 0);
  const std::array<double, 3> k[4] = {ToWorld(c, -a, -b, d), ToWorld(c, a, -b, d),
                                      ToWorld(c, a, b, d), ToWorld(c, -a, b, d)};
  for (int i = 0; i < 4; ++i) {
    lines.appendLine(o[0], o[1], o[2], k[i][0], k[i][1], k[i][2]);
    const auto& n = k[(i + 1) % 4];
    lines.appendLine(k[i][0], k[i][1], k[i][2], n[0], n[1], n[2]);
  }
  const auto tip = ToWorld(c, 0, -1.6 * b, d);  // image "up" (camera -y)
  lines.appendLine(k[0][0], k[0][1], k[0][2], tip[0], tip[1], tip[2]);
  lines.appendLine(k[1][0], k[1][1], k[1][2], tip[0], tip[1], tip[2]);
}

CSetOfLines::Ptr Polyline(const std::vector<TimedPoint>& pts, const mrpt::img::TColor& colour,
                          float width) {
  auto lines = CSetOfLines::Create();
  lines->setColor_u8(colour);
  lines->setLineWidth(width);
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const auto& a = pts[i - 1].position_m;
    const auto& b = pts[i].position_m;
    lines->appendLine(a[0], a[1], a[2], b[0], b[1], b[2]);
  }
  return lines;
}

double SceneScale(const ViewerSnapshot& snap) {
  const Box b = Extent(snap, false);
  if (!b.valid) return 10.0;
  return std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2], 2.0});
}

}  // namespace

void WindowOptions::Check() const {
  EVP_CONFIG_CHECK(width >= 320 && height >= 240, "window must be at least 320 x 240 pixels");
  EVP_CONFIG_CHECK(render_rate_hz > 0 && render_rate_hz <= 60, "render_rate_hz must be in (0, 60]");
  EVP_CONFIG_CHECK(plots_width > 0.1 && plots_width < 0.8, "plots_width must be in (0.1, 0.8)");
  EVP_CONFIG_CHECK(status_height > 0.1 && status_height < 0.8,
                   "status_height must be in (0.1, 0.8)");
  EVP_CONFIG_CHECK(point_size_px > 0, "point_size_px must be > 0");
}

ViewFit FitView(const ViewerSnapshot& snap) {
  ViewFit fit;
  Box b = Extent(snap, false);
  if (!b.valid) return fit;
  for (int i = 0; i < 3; ++i) fit.target_m[i] = 0.5 * (b.lo[i] + b.hi[i]);
  fit.target_m[2] = 0.5 * (std::min(b.lo[2], 0.0) + b.hi[2]);
  const double span =
      std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], 2.0 * (b.hi[2] - b.lo[2]), 4.0});
  fit.distance_m = 2.2 * span;
  return fit;
}

mrpt::opengl::COpenGLScene::Ptr SceneBuilder::Build(const ViewerSnapshot& snap, int width,
                                                    int height) const {
  auto scene = mrpt::opengl::COpenGLScene::Create();
  const double split = 1.0 - options_.plots_width;
  const int plots_w = std::max(64, static_cast<int>(std::lround(width * options_.plots_width)));
  const int status_w = std::max(64, width - plots_w);
  const int status_h = std::max(64, static_cast<int>(std::lround(height * options_.status_height)));

  // 3D view.
  auto main = scene->getViewport("main");
  main->setViewportPosition(0.0, options_.status_height, split, 1.0 - options_.status_height);
  main->setCustomBackgroundColor({0.09f, 0.10f, 0.13f, 1.0f});
  main->setViewportClipDistances(0.05f, 20000.0f);

  const Box box = Extent(snap, false);
  const double scale = SceneScale(snap);
  {
    // Ground grid covering the flight, in 1/2/5/10 m cells.
    double lo_x = -10, hi_x = 10, lo_y = -10, hi_y = 10, z = 0;
    if (box.valid) {
      const double margin = std::max(2.0, 0.15 * scale);
      lo_x = std::min(box.lo[0], 0.0) - margin;
      hi_x = std::max(box.hi[0], 0.0) + margin;
      lo_y = std::min(box.lo[1], 0.0) - margin;
      hi_y = std::max(box.hi[1], 0.0) + margin;
      z = std::min(0.0, box.lo[2]);
    }
    const double span = std::max(hi_x - lo_x, hi_y - lo_y);
    const double cell = span > 400   ? 20.0
                        : span > 150 ? 10.0
                        : span > 60  ? 5.0
                        : span > 25  ? 2.0
                                     : 1.0;
    lo_x = std::floor(lo_x / cell) * cell;
    hi_x = std::ceil(hi_x / cell) * cell;
    lo_y = std::floor(lo_y / cell) * cell;
    hi_y = std::ceil(hi_y / cell) * cell;
    auto grid = mrpt::opengl::CGridPlaneXY::Create(lo_x, hi_x, lo_y, hi_y, z, cell);
    grid->setColor_u8(mrpt::img::TColor(70, 76, 92));
    main->insert(grid);
  }
  main->insert(mrpt::opengl::stock_objects::CornerXYZSimple(std::max(1.0, 0.08 * scale), 2.0f));

  if (!snap.map_points.empty()) {
    auto cloud = mrpt::opengl::CPointCloud::Create();
    cloud->setPointSize(static_cast<float>(options_.point_size_px));
    cloud->setColor_u8(mrpt::img::TColor(205, 210, 220));
    for (const auto& p : snap.map_points) cloud->insertPoint(p[0], p[1], p[2]);
    main->insert(cloud);
  }
  const double kf_size = std::max(0.15, 0.015 * scale);
  if (!snap.keyframes.empty()) {
    auto kfs = CSetOfLines::Create();
    kfs->setColor_u8(mrpt::img::TColor(120, 220, 160));
    kfs->setLineWidth(1.0f);
    for (const auto& k : snap.keyframes) AddFrustum(*kfs, k, kf_size);
    main->insert(kfs);
  }
  main->insert(Polyline(snap.truth, style::kTruth3d, 2.0f));
  main->insert(Polyline(snap.estimate, style::kEstimate, 2.5f));
  const double cam_size = std::max(0.4, 0.04 * scale);
  if (snap.has_truth_camera) {
    auto cam = CSetOfLines::Create();
    cam->setColor_u8(style::kTruth3d);
    cam->setLineWidth(1.5f);
    AddFrustum(*cam, snap.truth_camera, 0.7 * cam_size);
    main->insert(cam);
  }
  if (snap.has_pose) {
    auto cam = CSetOfLines::Create();
    cam->setColor_u8(style::kEstimate);
    cam->setLineWidth(2.0f);
    AddFrustum(*cam, snap.current_camera, cam_size);
    main->insert(cam);
    // Camera axes (x red, y green, z blue = optical axis).
    const auto& c = snap.current_camera;
    auto axes = CSetOfLines::Create();
    axes->setLineWidth(2.0f);
    const auto o = ToWorld(c, 0, 0, 0);
    const mrpt::img::TColor colours[3] = {{230, 60, 60}, {60, 210, 60}, {80, 120, 255}};
    for (int i = 0; i < 3; ++i) {
      const auto e = ToWorld(c, i == 0 ? 0.6 * cam_size : 0, i == 1 ? 0.6 * cam_size : 0,
                             i == 2 ? 0.6 * cam_size : 0);
      auto one = CSetOfLines::Create();
      one->setLineWidth(2.0f);
      one->setColor_u8(colours[i]);
      one->appendLine(o[0], o[1], o[2], e[0], e[1], e[2]);
      main->insert(one);
    }
  }

  // Legend of the 3D view.
  mrpt::opengl::TFontParams font;
  font.vfont_name = "sans";
  font.vfont_scale = 14;
  font.draw_shadow = true;
  font.color = {0.9f, 0.92f, 0.95f, 1.0f};
  main->addTextMessage(10, -22, "3D view", 0, font);
  font.vfont_scale = 12;
  font.color = Colourf(style::kEstimate);
  main->addTextMessage(10, -42, "estimate + camera", 1, font);
  font.color = Colourf(style::kTruth3d);
  main->addTextMessage(10, -60, "ground truth", 2, font);
  font.color = {0.47f, 0.86f, 0.63f, 1.0f};
  char buf[96];
  std::snprintf(buf, sizeof buf, "keyframes %zu", snap.keyframes.size());
  main->addTextMessage(10, -78, buf, 3, font);
  font.color = {0.8f, 0.82f, 0.86f, 1.0f};
  std::snprintf(buf, sizeof buf, "map points %zu of %d", snap.map_points.size(),
                snap.map_total_points);
  main->addTextMessage(10, -96, buf, 4, font);
  if (!snap.pose_metric && snap.has_pose) {
    font.color = {1.0f, 0.45f, 0.35f, 1.0f};
    main->addTextMessage(10, -114, "estimate up to scale: shown unaligned", 5, font);
  }

  // Key legend along the bottom of the 3D view, two lines.
  std::string keys[2] = {"keys:", "     "};
  const auto& bindings = KeyBindings();
  for (std::size_t i = 0; i < bindings.size(); ++i) {
    keys[i < (bindings.size() + 1) / 2 ? 0 : 1] +=
        std::string("   ") + bindings[i].key + " " + bindings[i].help;
  }
  keys[1] += "   f fit view";
  font.vfont_scale = 11;
  font.color = {0.55f, 0.78f, 1.0f, 1.0f};
  main->addTextMessage(10, 24, keys[0], 6, font);
  main->addTextMessage(10, 8, keys[1], 7, font);

  // 2D panels as image viewports (pixel-exact at the current window size).
  auto plots = scene->createViewport("plots");
  plots->setViewportPosition(split, 0.0, options_.plots_width, 1.0);
  plots->setImageView(DrawPlotsPanel(snap, plots_w, height));
  auto status = scene->createViewport("status");
  status->setViewportPosition(0.0, 0.0, split, options_.status_height);
  status->setImageView(DrawStatusPanel(snap, status_w, status_h, title_));
  return scene;
}

}  // namespace evp::gui
