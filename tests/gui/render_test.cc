// The viewer's drawing without a window: plots into images, and the whole scene rendered
// off-screen (EGL) from a model fed with a synthetic circle flight.
#include <gtest/gtest.h>
#include <mrpt/opengl/CFBORender.h>

#include <cstdlib>
#include <string>

#include "circle_flight.h"
#include "evp/gui/plot_canvas.h"
#include "evp/gui/scene_builder.h"
#include "evp/gui/viewer_model.h"
#include "evp/gui/viewer_panels.h"
#include "png_checks.h"

namespace evp::gui {
namespace {

TEST(PlotCanvas, NiceTicks) {
  auto t = NiceTicks(0.0, 10.0, 5);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_DOUBLE_EQ(t[1], 2.0);
  t = NiceTicks(-0.37, 0.41, 4);
  ASSERT_GE(t.size(), 3u);
  EXPECT_NEAR(t[1] - t[0], 0.2, 1e-12);
  EXPECT_GE(t.front(), -0.37);
  EXPECT_LE(t.back(), 0.41);
  EXPECT_TRUE(NiceTicks(1.0, 1.0).empty());
  EXPECT_EQ(TickLabel(0.2, 0.2), "0.2");
  EXPECT_EQ(TickLabel(20, 10), "20");
  EXPECT_EQ(TickLabel(0.05, 0.05), "0.05");
}

TEST(PlotCanvas, DrawsSeriesInTheirColours) {
  mrpt::img::CImage img(400, 300, mrpt::img::CH_RGB);
  PlotSpec spec;
  spec.title = "test";
  PlotSeries s;
  s.color = mrpt::img::TColor(255, 0, 0);
  s.width = 2;
  for (int i = 0; i < 50; ++i) {
    s.x.push_back(i);
    s.y.push_back(i * i);
  }
  spec.series = {s};
  DrawPlot(img, 0, 0, 400, 300, spec);
  EXPECT_GT(test::CountColour(img, s.color, 10), 300);
  // Nothing drawn outside the rectangle given.
  mrpt::img::CImage big(800, 300, mrpt::img::CH_RGB);
  big.filledRectangle(0, 0, 799, 299, mrpt::img::TColor(0, 0, 0));
  DrawPlot(big, 0, 0, 400, 300, spec);
  EXPECT_EQ(test::CountColour(big, mrpt::img::TColor(0, 0, 0), 0, 400, 0, 800, 300), 400 * 300);
}

TEST(PlotCanvas, EqualAspectKeepsACircleRound) {
  mrpt::img::CImage img(600, 300, mrpt::img::CH_RGB);
  PlotSpec spec;
  spec.equal_aspect = true;
  PlotSeries s;
  s.color = mrpt::img::TColor(0, 0, 255);
  for (int i = 0; i <= 360; ++i) {
    s.x.push_back(10 * std::cos(i * M_PI / 180));
    s.y.push_back(10 * std::sin(i * M_PI / 180));
  }
  spec.series = {s};
  DrawPlot(img, 0, 0, 600, 300, spec);
  int xmin = 600, xmax = 0, ymin = 300, ymax = 0;
  for (int y = 0; y < 300; ++y) {
    for (int x = 0; x < 600; ++x) {
      if (test::CountColour(img, s.color, 10, x, y, x + 1, y + 1)) {
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
        ymin = std::min(ymin, y);
        ymax = std::max(ymax, y);
      }
    }
  }
  ASSERT_GT(xmax - xmin, 50);
  EXPECT_NEAR(static_cast<double>(xmax - xmin) / (ymax - ymin), 1.0, 0.05);
}

// A model that has seen `seconds` of the circle flight.
std::shared_ptr<const ViewerSnapshot> FlightSnapshot(double seconds) {
  test::CircleFlight flight;
  ViewerModel m;
  const double dt = 0.05;
  for (int i = 0; i * dt <= seconds; ++i) {
    const double t = i * dt;
    const int64_t recv = flight.t0_utime + static_cast<int64_t>(t * 1e6);
    m.OnGroundTruth(flight.Truth(t), recv);
    m.OnPose(flight.Pose(t), recv + 2000);
    m.OnTelemetry(flight.Telemetry(t), recv);
    if (i % 20 == 0) {
      m.OnSlamMap(flight.Map(t), recv);
      m.OnSlamStatus(flight.Status(t), recv);
      m.OnNodeStatus(flight.NodeStatus(t, "evp-slam", i / 100), recv);
    }
  }
  return m.Snapshot(flight.t0_utime + static_cast<int64_t>(seconds * 1e6));
}

TEST(Panels, PlotsShowEstimateAndTruth) {
  auto snap = FlightSnapshot(30.0);
  auto img = DrawPlotsPanel(*snap, 480, 800);
  EXPECT_EQ(img.getWidth(), 480u);
  EXPECT_GT(test::CountColour(img, style::kEstimate, 12), 1000);
  EXPECT_GT(test::CountColour(img, style::kTruth, 12), 1000);
  EXPECT_GT(test::CountColour(img, style::kError, 12), 200);
  auto status = DrawStatusPanel(*snap, 800, 240, "EVP test");
  EXPECT_GT(test::DistinctColours(status), 5);
  EXPECT_GT(test::CountColour(status, style::kGood, 20), 20);  // "OK" in green
}

TEST(Scene, RendersOffscreen) {
  auto snap = FlightSnapshot(30.0);
  WindowOptions w;
  SceneBuilder builder(w, "EVP viewer render test");
  auto scene = builder.Build(*snap, w.width, w.height);
  ASSERT_TRUE(scene->getViewport("plots"));
  ASSERT_TRUE(scene->getViewport("status"));
  mrpt::img::CImage img;
  try {
    mrpt::opengl::CFBORender render(w.width, w.height);
    const ViewFit f = FitView(*snap);
    auto& cam = render.getCamera(*scene);
    cam.setPointingAt(f.target_m[0], f.target_m[1], f.target_m[2]);
    cam.setZoomDistance(f.distance_m);
    cam.setAzimuthDegrees(f.azimuth_deg);
    cam.setElevationDegrees(f.elevation_deg);
    render.render_RGB(*scene, img);
  } catch (const std::exception& e) {
    GTEST_SKIP() << "no off-screen OpenGL (EGL): " << e.what();
  }
  ASSERT_EQ(img.getWidth(), static_cast<size_t>(w.width));
  ASSERT_EQ(img.getHeight(), static_cast<size_t>(w.height));
  img.saveToFile("gui_render_test.png");
  EXPECT_GT(test::DistinctColours(img), 20);
  // The estimated trajectory in the 3D view (left, upper part of the window).
  const int split = static_cast<int>(w.width * (1 - w.plots_width));
  const int view_h = static_cast<int>(w.height * (1 - w.status_height));
  EXPECT_GT(test::CountColour(img, style::kEstimate, 30, 0, 0, split, view_h), 200);
  EXPECT_GT(test::CountColour(img, style::kTruth3d, 30, 0, 0, split, view_h), 200);
  // And in the plots (right column).
  EXPECT_GT(test::CountColour(img, style::kEstimate, 30, split, 0, w.width, w.height), 1000);
}

TEST(Scene, FitViewFramesTheFlight) {
  auto snap = FlightSnapshot(40.0);  // a whole lap: x in [0, 20], y in [-10, 10]
  const ViewFit f = FitView(*snap);
  EXPECT_NEAR(f.target_m[0], 10.0, 1.5);
  EXPECT_NEAR(f.target_m[1], 0.0, 1.5);
  EXPECT_GT(f.distance_m, 20.0);
  EXPECT_LT(f.distance_m, 100.0);
}

}  // namespace
}  // namespace evp::gui
