#include "evp/render/ground_texture.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "evp/common/options.h"

namespace evp::render {
namespace {

TEST(GroundTexture, MissingImageFallsBackToTheProceduralTexture) {
  GroundOptions g;
  g.image_path = "/nonexistent/ground.jpg";
  g.procedural.size_px = 512;
  auto t = GroundTexture::Load(g);
  EXPECT_TRUE(t->procedural());
  EXPECT_EQ(t->size(), cv::Size(512, 512));
  cv::Scalar mean, stddev;
  cv::meanStdDev(t->levels()[0], mean, stddev);
  EXPECT_GT(stddev[0], 15.0);  // textured, not flat
  g.fallback_to_procedural = false;
  EXPECT_THROW(GroundTexture::Load(g), ConfigError);
}

TEST(GroundTexture, ProceduralTextureIsSeeded) {
  ProceduralTextureOptions p;
  p.size_px = 256;
  p.seed = 3;
  const cv::Mat a = MakeProceduralTexture(p, false), b = MakeProceduralTexture(p, false);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  p.seed = 4;
  EXPECT_GT(cv::norm(a, MakeProceduralTexture(p, false), cv::NORM_L1), 1000.0);
  const cv::Mat c = MakeProceduralTexture(p, true);
  EXPECT_EQ(c.type(), CV_8UC3);
}

TEST(GroundTexture, PlacementMapsTheCentreAndAxes) {
  GroundOptions g;
  g.width_m = 10.0;  // 1000 px -> 0.01 m/px
  g.centre_x_m = 5.0;
  g.centre_y_m = -3.0;
  g.yaw_deg = 90.0;
  auto t = GroundTexture::FromImage(cv::Mat(500, 1000, CV_8U, cv::Scalar(1)), g);
  EXPECT_DOUBLE_EQ(t->metres_per_px(), 0.01);
  const Eigen::Vector2d c = t->GroundFromTexture({499.5, 249.5});
  EXPECT_NEAR(c.x(), 5.0, 1e-12);
  EXPECT_NEAR(c.y(), -3.0, 1e-12);
  // Rotated 90 deg counter-clockwise: the image's right axis points north.
  const Eigen::Vector2d r = t->GroundFromTexture({599.5, 249.5});
  EXPECT_NEAR(r.x(), 5.0, 1e-12);
  EXPECT_NEAR(r.y(), -2.0, 1e-12);
  const Eigen::Vector2d back = t->TextureFromGround(r);
  EXPECT_NEAR(back.x(), 599.5, 1e-9);
  EXPECT_NEAR(back.y(), 249.5, 1e-9);
  EXPECT_GE(t->levels().size(), 4u);
  EXPECT_EQ(t->levels()[1].size(), cv::Size(500, 250));
}

TEST(GroundTexture, BadOptionsAreConfigErrors) {
  auto bad = [](auto edit) {
    GroundOptions g;
    edit(g);
    EXPECT_THROW(GroundTexture::Load(g), ConfigError);
  };
  bad([](GroundOptions& g) { g.metres_per_px = 0; });
  bad([](GroundOptions& g) { g.width_m = -1; });
  bad([](GroundOptions& g) { g.border = "mirror"; });
  bad([](GroundOptions& g) { g.procedural.size_px = 10; });
  bad([](GroundOptions& g) { g.procedural.row_contrast = 2; });
  EXPECT_THROW(GroundTexture::FromImage(cv::Mat(), GroundOptions{}), ConfigError);
}

TEST(GroundTexture, LoadsSharedImageryIgnoringExifOrientation) {
  const char* shared = std::getenv("EVP_SHARED_DATA");
  const std::string path =
      std::string(shared ? shared : "") + "/textures/football_pitch_grass_boruszyn_img_4955.jpg";
  if (!shared || !std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  GroundOptions g;
  g.image_path = path;
  g.metres_per_px = 0.035;
  g.fallback_to_procedural = false;
  auto t = GroundTexture::Load(g);
  EXPECT_FALSE(t->procedural());
  EXPECT_EQ(t->size(), cv::Size(4608, 3456));  // stored grid, EXIF rotation ignored
  EXPECT_EQ(t->levels()[0].channels(), 1);
}

}  // namespace
}  // namespace evp::render
