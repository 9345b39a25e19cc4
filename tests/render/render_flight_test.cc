#include "render_flight.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "evp/common/options.h"

namespace evp::render {
namespace {

namespace fs = std::filesystem;

std::vector<std::vector<double>> ReadRows(const fs::path& p,
                                          std::vector<std::string>* names = nullptr) {
  std::ifstream in(p);
  std::string line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::vector<double> v;
    std::string tok;
    while (ss >> tok) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (*end == '\0') {
        v.push_back(x);
      } else if (names) {
        names->push_back(tok);
      }
    }
    rows.push_back(v);
  }
  return rows;
}

Scenario Small() {
  Scenario s;
  s.name = "test";
  s.ground.procedural.size_px = 1024;
  s.ground.metres_per_px = 0.02;
  s.ground.centre_x_m = 3.0;
  s.trajectory.type = "circle";
  s.trajectory.altitude_m = 5.0;
  s.trajectory.speed_m_s = 1.0;
  s.trajectory.hover_s = 0.2;
  s.trajectory.circle.radius_m = 3.0;
  s.trajectory.circle.centre_x_m = 3.0;
  s.capture.exposure_s = 0.0;
  s.render.noise_sigma = 0.0;
  return s;
}

TEST(RenderFlight, WritesAConsistentDataset) {
  const Scenario s = Small();
  const std::string dir = ::testing::TempDir() + "/evp_render_flight";
  fs::remove_all(dir);
  const RenderFlightStats stats = RenderFlightDataset(s, dir, 12);
  EXPECT_EQ(stats.frames, 12);
  std::vector<std::string> names;
  const auto rgb = ReadRows(fs::path(dir) / "rgb.txt", &names);
  const auto gt = ReadRows(fs::path(dir) / "groundtruth.txt");
  const auto tel = ReadRows(fs::path(dir) / "telemetry.txt");
  ASSERT_EQ(rgb.size(), 12u);
  ASSERT_EQ(gt.size(), 12u);
  ASSERT_EQ(names.size(), 12u);
  EXPECT_NEAR(rgb[3][0], 3.0 / 30.0, 1e-6);
  EXPECT_NEAR(gt[3][0], rgb[3][0], 1e-9);
  // Take-off origin: the first camera is straight above the origin.
  EXPECT_NEAR(gt[0][1], 0.0, 1e-6);
  EXPECT_NEAR(gt[0][2], 0.0, 1e-6);
  EXPECT_NEAR(gt[0][3], 5.0, 0.2);
  // 50 Hz telemetry over 11 frame intervals; range = camera height within the noise.
  EXPECT_EQ(tel.size(), std::size_t(std::floor(11.0 / 30.0 * 50.0 + 1e-9)) + 1);
  ASSERT_EQ(tel[0].size(), 7u);
  EXPECT_NEAR(tel[0][1], gt[0][3], 5 * s.telemetry.range_noise_m);
  // Telemetry attitude (world_from_body) = ground-truth camera rotation * camera_from_body.
  const Eigen::Quaterniond q_cam(gt[0][7], gt[0][4], gt[0][5], gt[0][6]);
  const Eigen::Quaterniond q_body(tel[0][3], tel[0][4], tel[0][5], tel[0][6]);
  const Eigen::Matrix3d expect =
      q_cam.toRotationMatrix() * DownwardBodyFromCamera().linear().transpose();
  EXPECT_LT(Eigen::AngleAxisd(expect.transpose() * q_body.toRotationMatrix()).angle(),
            6 * s.telemetry.attitude_noise_deg * M_PI / 180.0);
  // The stored image is what the renderer makes at the ground-truth pose (field frame).
  const FlightPath flight(s.trajectory);
  const Eigen::Vector3d origin(flight.At(0).world_from_body.translation().x(),
                               flight.At(0).world_from_body.translation().y(), 0.0);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q_cam.toRotationMatrix();
  pose.translation() = Eigen::Vector3d(gt[0][1], gt[0][2], gt[0][3]) + origin;
  Renderer renderer(GroundTexture::Load(s.ground), s.render);
  const cv::Mat expected = renderer.RenderGeometry(pose);
  const cv::Mat stored = cv::imread((fs::path(dir) / names[0]).string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(stored.empty());
  EXPECT_LE(cv::norm(expected, stored, cv::NORM_INF), 2.0);
  // camera.yaml reads back as the intrinsics.
  const CameraIntrinsics cam =
      LoadOptionsFile<CameraIntrinsics>((fs::path(dir) / "camera.yaml").string());
  EXPECT_EQ(cam.fx, s.render.camera.fx);
  EXPECT_EQ(cam.width, 640);
}

TEST(RenderFlight, ScenarioFilesLoadAndRender) {
  const char* src = std::getenv("EVP_SOURCE_DIR");
  if (!src) GTEST_SKIP() << "EVP_SOURCE_DIR not set";
  int found = 0;
  for (const auto& e : fs::directory_iterator(fs::path(src) / "config" / "scenarios")) {
    if (e.path().extension() != ".yaml") continue;
    ++found;
    SCOPED_TRACE(e.path().string());
    const Scenario s = LoadScenario(e.path().string());
    EXPECT_FALSE(s.ground.image_path.empty());
    const std::string dir = ::testing::TempDir() + "/evp_scenario_" + s.name;
    fs::remove_all(dir);
    const RenderFlightStats stats = RenderFlightDataset(s, dir, 2);
    EXPECT_EQ(stats.frames, 2);
    EXPECT_TRUE(fs::exists(fs::path(dir) / "rgb" / ("000001." + s.capture.image_format)));
  }
  EXPECT_GE(found, 4);
}

TEST(RenderFlight, RelativeImagePathsAndBadScenarios) {
  const std::string dir = ::testing::TempDir() + "/evp_scenario_paths";
  fs::create_directories(dir);
  std::ofstream(dir + "/s.yaml") << "ground: {image_path: textures/x.jpg}\n";
  EXPECT_EQ(LoadScenario(dir + "/s.yaml").ground.image_path,
            (fs::path(dir) / "textures/x.jpg").lexically_normal().string());
  std::ofstream(dir + "/bad.yaml") << "trajectory: {type: circle, radius_m: 2}\n";
  EXPECT_THROW(LoadScenario(dir + "/bad.yaml"), ConfigError);  // radius_m belongs in circle:
  std::ofstream(dir + "/bad2.yaml") << "capture: {fps: 30, exposure_s: 0.1}\n";
  EXPECT_THROW(LoadScenario(dir + "/bad2.yaml"), ConfigError);  // longer than a frame
}

}  // namespace
}  // namespace evp::render
