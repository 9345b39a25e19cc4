#include "evp/render/renderer.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "evp/common/options.h"
#include "render_test_util.h"

namespace evp::render {
namespace {

using testing::Centroid;
using testing::DotTexture;
using testing::DownCamera;

struct DotScene {
  std::vector<cv::Point2d> dots;
  std::shared_ptr<const GroundTexture> ground;
};

DotScene MakeDots(int step, double sigma, double metres_per_px) {
  DotScene s;
  GroundOptions g;
  g.metres_per_px = metres_per_px;
  g.centre_x_m = 1.5;
  g.centre_y_m = -2.0;
  g.yaw_deg = 20.0;
  g.border = "constant";
  g.border_value = 0;
  s.ground = GroundTexture::FromImage(DotTexture(1600, 1200, step, sigma, &s.dots), g);
  return s;
}

// Projects every dot with the camera and checks that the rendered blob sits at that pixel.
void ExpectDotsWhereProjected(Renderer& renderer, const DotScene& scene,
                              const Eigen::Isometry3d& world_from_camera, int window, double tol_px,
                              int min_dots) {
  const cv::Mat img = renderer.RenderGeometry(world_from_camera);
  int checked = 0;
  double worst = 0.0;
  for (const auto& d : scene.dots) {
    const Eigen::Vector2d xy = scene.ground->GroundFromTexture(Eigen::Vector2d(d.x, d.y));
    Eigen::Vector2d px, c;
    if (!renderer.Project(world_from_camera, Eigen::Vector3d(xy.x(), xy.y(), 0.0), &px)) continue;
    if (!Centroid(img, px, window, &c)) continue;
    worst = std::max(worst, (c - px).norm());
    ++checked;
  }
  EXPECT_GE(checked, min_dots);
  EXPECT_LT(worst, tol_px);
}

TEST(Renderer, GroundPointsAppearWhereTheCameraProjectsThem) {
  const DotScene scene = MakeDots(80, 3.0, 0.01);
  RenderOptions o;
  Renderer renderer(scene.ground, o);
  ExpectDotsWhereProjected(renderer, scene, DownCamera({1.2, -1.7, 3.0}, 30.0, -4.0, 5.0), 8, 0.25,
                           15);
}

TEST(Renderer, GroundPointsMatchWithDistortion) {
  const DotScene scene = MakeDots(80, 3.0, 0.01);
  RenderOptions o;
  o.camera.k1 = -0.12;
  o.camera.k2 = 0.02;
  o.camera.p1 = 0.001;
  o.camera.p2 = -0.0005;
  Renderer renderer(scene.ground, o);
  ExpectDotsWhereProjected(renderer, scene, DownCamera({1.6, -2.2, 2.5}, -50.0, 6.0, -3.0), 8, 0.3,
                           15);
}

TEST(Renderer, GroundPointsMatchWhenMinifiedThroughThePyramid) {
  const DotScene scene = MakeDots(160, 12.0, 0.01);
  RenderOptions o;
  Renderer renderer(scene.ground, o);
  const Eigen::Isometry3d pose = DownCamera({1.5, -2.0, 25.0}, 10.0, 2.0, -2.0);
  EXPECT_GT(renderer.Minification(pose), 4.0);  // well into the pyramid
  ExpectDotsWhereProjected(renderer, scene, pose, 6, 0.3, 8);
}

TEST(Renderer, ImageTopPointsToTheBodyForwardAxis) {
  GroundOptions g;
  g.border = "constant";
  g.border_value = 0;
  g.metres_per_px = 0.01;
  cv::Mat tex = cv::Mat::zeros(1000, 1000, CV_8U);
  // A dot 0.5 m north of the texture centre (at the world origin): 70 px from the image centre
  // seen from 3 m.
  cv::circle(tex, cv::Point(500, 450), 8, cv::Scalar(255), -1);
  auto ground = GroundTexture::FromImage(tex, g);
  Renderer renderer(ground, RenderOptions{});
  const double d = 420.0 * 0.5 / 3.0;
  auto centroid = [](const cv::Mat& img) {
    const cv::Moments m = cv::moments(img);
    return cv::Point2d(m.m10 / m.m00, m.m01 / m.m00);
  };
  // Heading north (yaw 90 deg): the northern dot must appear above the image centre.
  cv::Point2d c = centroid(renderer.RenderGeometry(DownCamera({0.005, -0.005, 3.0}, 90.0)));
  EXPECT_NEAR(c.x, 319.5, 1.0);
  EXPECT_NEAR(c.y, 189.5 - d, 1.0);
  // Heading east: north is to the left.
  c = centroid(renderer.RenderGeometry(DownCamera({0.005, -0.005, 3.0}, 0.0)));
  EXPECT_NEAR(c.x, 319.5 - d, 1.0);
  EXPECT_NEAR(c.y, 189.5, 1.0);
}

TEST(Renderer, PyramidPreventsAliasingOfFineTexture) {
  cv::Mat checker(2048, 2048, CV_8U);
  for (int y = 0; y < checker.rows; ++y)
    for (int x = 0; x < checker.cols; ++x) checker.at<uint8_t>(y, x) = ((x + y) % 2) ? 230 : 25;
  GroundOptions g;
  g.metres_per_px = 0.01;
  auto ground = GroundTexture::FromImage(checker, g);
  const Eigen::Isometry3d pose = DownCamera({0.1, 0.2, 30.0}, 17.0, 1.0, 2.0);
  cv::Scalar mean, stddev;
  RenderOptions o;
  Renderer good(ground, o);
  cv::meanStdDev(good.RenderGeometry(pose), mean, stddev);
  EXPECT_LT(stddev[0], 6.0);  // the checker averages out to flat gray
  EXPECT_NEAR(mean[0], 127.5, 5.0);
  o.antialias = false;
  Renderer aliased(ground, o);
  cv::meanStdDev(aliased.RenderGeometry(pose), mean, stddev);
  EXPECT_GT(stddev[0], 25.0);  // point sampling of the checker: moire
}

TEST(Renderer, RaysAboveTheHorizonGetTheSkyValue) {
  GroundOptions g;
  auto ground = GroundTexture::FromImage(cv::Mat(500, 500, CV_8U, cv::Scalar(200)), g);
  RenderOptions o;
  o.sky_value = 7;
  Renderer renderer(ground, o);
  // Pitched up by 70 deg: the camera looks ahead, the image top sees the sky.
  const cv::Mat img = renderer.RenderGeometry(DownCamera({0, 0, 2.0}, 0.0, -70.0));
  EXPECT_EQ(img.at<uint8_t>(0, 320), 7);
  EXPECT_EQ(img.at<uint8_t>(379, 320), 200);
}

TEST(Renderer, WrapBorderTilesTheGround) {
  GroundOptions g;
  g.border = "wrap";
  g.metres_per_px = 0.005;
  g.procedural.size_px = 512;  // 2.56 m
  auto ground = GroundTexture::Load(g);
  for (const double k1 : {0.0, -0.1}) {  // pre-tiled warp, and per-pixel maps with folding
    RenderOptions o;
    o.camera.k1 = k1;
    Renderer renderer(ground, o);
    // Whole tiles apart (2.56 m): the same view. Far from the first tile, and seeing more than
    // a tile (6 m up: 9 x 5.4 m).
    for (const double h : {1.0, 6.0}) {
      const cv::Mat a = renderer.RenderGeometry(DownCamera({0.3, 0.1, h}, 20.0));
      const cv::Mat b =
          renderer.RenderGeometry(DownCamera({0.3 + 3 * 2.56, 0.1 - 5 * 2.56, h}, 20.0));
      double max_diff = 0;
      cv::minMaxLoc(cv::abs(a - b) + cv::abs(b - a), nullptr, &max_diff);
      EXPECT_LE(max_diff, 2.0) << "k1 " << k1 << " altitude " << h;
    }
  }
}

std::shared_ptr<const GroundTexture> Procedural() {
  GroundOptions g;
  g.procedural.size_px = 1024;
  return GroundTexture::Load(g);
}

TEST(Renderer, DeterministicForASeedAndFrameIndex) {
  RenderOptions o;
  o.noise_sigma = 3.0;
  o.seed = 42;
  auto ground = Procedural();
  Renderer a(ground, o), b(ground, o);
  RenderRequest r;
  r.world_from_camera = DownCamera({1.0, 2.0, 8.0}, 33.0, 1.0, 1.0);
  r.frame_index = 5;
  const cv::Mat ia = a.Render(r), ib = b.Render(r);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  r.frame_index = 6;
  EXPECT_GT(cv::norm(ia, a.Render(r), cv::NORM_L1), 0.0);  // new noise for a new frame
  r.frame_index = 5;
  EXPECT_EQ(cv::norm(ia, a.Render(r), cv::NORM_INF), 0.0);  // order does not matter
}

cv::Mat Flat(int value, const RenderOptions& o, const RenderRequest& r) {
  GroundOptions g;
  auto ground = GroundTexture::FromImage(cv::Mat(800, 800, CV_8U, cv::Scalar(value)), g);
  Renderer renderer(ground, o);
  return renderer.Render(r);
}

TEST(Renderer, GainOffsetNoiseAndVignettingAreBounded) {
  RenderRequest r;
  r.world_from_camera = DownCamera({0, 0, 5.0}, 0.0);
  RenderOptions o;
  o.gain = 0.5;
  o.offset = 10.0;
  r.gain = 1.2;
  cv::Mat img = Flat(200, o, r);
  double lo, hi;
  cv::minMaxLoc(img, &lo, &hi);
  EXPECT_EQ(lo, 130.0);  // 200 * 0.5 * 1.2 + 10
  EXPECT_EQ(hi, 130.0);

  o = RenderOptions{};
  r.gain = 1.0;
  o.noise_sigma = 4.0;
  cv::Scalar mean, stddev;
  cv::meanStdDev(Flat(128, o, r), mean, stddev);
  EXPECT_NEAR(mean[0], 128.0, 0.1);
  EXPECT_NEAR(stddev[0], 4.0, 0.15);

  o.noise_sigma = 60.0;  // saturates at 0 and 255, never wraps
  img = Flat(250, o, r);
  cv::minMaxLoc(img, &lo, &hi);
  EXPECT_EQ(hi, 255.0);
  EXPECT_GT(cv::mean(img)[0], 190.0);

  o = RenderOptions{};
  o.vignetting = 0.3;
  img = Flat(200, o, r);
  EXPECT_NEAR(img.at<uint8_t>(190, 320), 200, 1);
  EXPECT_NEAR(img.at<uint8_t>(0, 0), 140, 1);
  EXPECT_NEAR(img.at<uint8_t>(379, 639), 140, 1);
}

TEST(Renderer, MotionBlurFollowsTheMotion) {
  const DotScene scene = MakeDots(80, 2.0, 0.01);
  RenderOptions o;
  o.motion_blur_max_samples = 32;
  Renderer renderer(scene.ground, o);
  RenderRequest r;
  r.world_from_camera = DownCamera({1.5, -2.0, 3.0}, 0.0);
  const cv::Mat sharp = renderer.Render(r);

  // No motion during the exposure: the same image.
  r.has_exposure = true;
  r.world_from_camera_open = r.world_from_camera_close = r.world_from_camera;
  EXPECT_EQ(cv::norm(sharp, renderer.Render(r), cv::NORM_INF), 0.0);

  // 0.1 m east at 3 m: 14 px of image motion along the image y axis (east = body forward at yaw 0
  // = image up). Blobs smear vertically, not horizontally.
  r.world_from_camera_open = DownCamera({1.45, -2.0, 3.0}, 0.0);
  r.world_from_camera_close = DownCamera({1.55, -2.0, 3.0}, 0.0);
  EXPECT_NEAR(renderer.ImageMotionPx(r.world_from_camera_open, r.world_from_camera_close), 14.0,
              0.1);
  const cv::Mat blurred = renderer.Render(r);
  double sharp_max, blurred_max;
  cv::minMaxLoc(sharp, nullptr, &sharp_max);
  cv::minMaxLoc(blurred, nullptr, &blurred_max);
  EXPECT_LT(blurred_max, 0.5 * sharp_max);
  EXPECT_NEAR(cv::mean(blurred)[0], cv::mean(sharp)[0], 0.05 * cv::mean(sharp)[0]);
  auto gradients = [](const cv::Mat& img) {
    cv::Mat gx, gy;
    cv::Sobel(img, gx, CV_32F, 1, 0);
    cv::Sobel(img, gy, CV_32F, 0, 1);
    return std::make_pair(cv::norm(gx), cv::norm(gy));
  };
  const auto [sharp_gx, sharp_gy] = gradients(sharp);
  const auto [blur_gx, blur_gy] = gradients(blurred);
  EXPECT_LT(blur_gy, 0.5 * sharp_gy);
  EXPECT_GT(blur_gx, 1.3 * blur_gy);
}

TEST(Renderer, BadOptionsAreConfigErrors) {
  auto ground = Procedural();
  auto bad = [&](auto edit) {
    RenderOptions o;
    edit(o);
    EXPECT_THROW(Renderer(ground, o), ConfigError);
  };
  bad([](RenderOptions& o) { o.camera.fx = 0; });
  bad([](RenderOptions& o) { o.camera.width = 0; });
  bad([](RenderOptions& o) { o.camera.cx = 700; });
  bad([](RenderOptions& o) { o.camera.k1 = NAN; });
  bad([](RenderOptions& o) { o.noise_sigma = -1; });
  bad([](RenderOptions& o) { o.vignetting = 1.0; });
  bad([](RenderOptions& o) { o.gain = 0.0; });
  bad([](RenderOptions& o) { o.motion_blur_max_samples = 0; });
  EXPECT_THROW(Renderer(nullptr, RenderOptions{}), ConfigError);
  RenderOptions o;
  EXPECT_THROW(ReadOptions(ParseYaml("camera: {fx: 300, fxx: 2}\n", "t"), "render", &o),
               ConfigError);
  ReadOptions(ParseYaml("camera: {fx: 300}\nnoise_sigma: 2\n", "t"), "render", &o);
  EXPECT_EQ(o.camera.fx, 300.0);
  EXPECT_EQ(o.noise_sigma, 2.0);
}

}  // namespace
}  // namespace evp::render

namespace evp::render {
namespace {

TEST(Renderer, ColorGroundRendersColorWithEffects) {
  GroundOptions g;
  g.color = true;
  g.procedural.size_px = 512;
  auto ground = GroundTexture::Load(g);
  ASSERT_EQ(ground->levels()[0].type(), CV_8UC3);
  RenderOptions o;
  o.noise_sigma = 2.0;
  o.vignetting = 0.2;
  o.gain = 0.8;
  Renderer renderer(ground, o);
  RenderRequest r;
  r.world_from_camera = testing::DownCamera({0.5, 0.5, 6.0}, 10.0);
  r.has_exposure = true;
  r.world_from_camera_open = testing::DownCamera({0.45, 0.5, 6.0}, 10.0);
  r.world_from_camera_close = testing::DownCamera({0.55, 0.5, 6.0}, 10.0);
  const cv::Mat img = renderer.Render(r);
  EXPECT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.size(), cv::Size(640, 380));
  const cv::Mat plain = renderer.RenderGeometry(r.world_from_camera);
  const cv::Scalar a = cv::mean(img), b = cv::mean(plain);
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT(a[c], 0.85 * b[c]);  // gain 0.8 and vignetting darken every channel
    EXPECT_GT(a[c], 0.6 * b[c]);
  }
}

}  // namespace
}  // namespace evp::render
