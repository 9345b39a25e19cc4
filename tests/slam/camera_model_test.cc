#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <random>

#include "evp/common/options.h"
#include "evp/slam/camera/camera_options.h"
#include "evp/slam/camera/pinhole_radtan.h"

namespace evp::slam {
namespace {

// EuRoC-like calibration with noticeable barrel distortion.
PinholeRadtan EurocLike() {
  return PinholeRadtan(752, 480, {458.654, 457.296, 367.215, 248.375},
                       {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0});
}

// Strong distortion with every coefficient non-zero (exercises every Jacobian term).
PinholeRadtan Strong() {
  return PinholeRadtan(640, 480, {400.0, 410.0, 330.0, 235.0}, {-0.3, 0.12, 0.004, -0.003, -0.02});
}

Eigen::Vector3d RandomPointInView(std::mt19937& rng, double spread) {
  std::uniform_real_distribution<double> xy(-spread, spread), z(0.5, 20.0);
  const double depth = z(rng);
  return {xy(rng) * depth, xy(rng) * depth, depth};
}

TEST(PinholeRadtanTest, ProjectUnprojectRoundTrip) {
  std::mt19937 rng(11);
  for (const PinholeRadtan& cam : {EurocLike(), Strong()}) {
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p = RandomPointInView(rng, 0.7);
      Eigen::Vector2d px;
      ASSERT_TRUE(cam.Project(p, &px));
      const Eigen::Vector3d ray = cam.Unproject(px);
      EXPECT_NEAR(ray.z(), 1.0, 0.0);
      EXPECT_NEAR(ray.x(), p.x() / p.z(), 1e-8);
      EXPECT_NEAR(ray.y(), p.y() / p.z(), 1e-8);
    }
  }
}

TEST(PinholeRadtanTest, RejectsPointsBehindCamera) {
  const PinholeRadtan cam = EurocLike();
  Eigen::Vector2d px(-7.0, -7.0);
  EXPECT_FALSE(cam.Project({0.1, 0.2, -1.0}, &px));
  EXPECT_FALSE(cam.Project({0.1, 0.2, 0.0}, &px));
  EXPECT_EQ(px, Eigen::Vector2d(-7.0, -7.0));
}

TEST(PinholeRadtanTest, MatchesOpenCvProjectPoints) {
  const PinholeRadtan cam = Strong();
  const PinholeIntrinsics k = cam.intrinsics();
  const RadTanDistortion& d = cam.distortion();
  std::mt19937 rng(12);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p = RandomPointInView(rng, 0.7);
    points.emplace_back(p.x(), p.y(), p.z());
  }
  const cv::Matx33d kmat(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const std::vector<double> dist = {d.k1, d.k2, d.p1, d.p2, d.k3};
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), kmat, dist, expected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d px;
    ASSERT_TRUE(cam.Project({points[i].x, points[i].y, points[i].z}, &px));
    EXPECT_NEAR(px.x(), expected[i].x, 1e-6);
    EXPECT_NEAR(px.y(), expected[i].y, 1e-6);
  }
}

TEST(PinholeRadtanTest, AnalyticJacobianMatchesNumeric) {
  std::mt19937 rng(13);
  for (const PinholeRadtan& cam : {EurocLike(), Strong()}) {
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector3d p = RandomPointInView(rng, 0.7);
      Eigen::Vector2d px;
      Eigen::Matrix<double, 2, 3> analytic;
      ASSERT_TRUE(cam.ProjectWithJacobian(p, &px, &analytic));
      Eigen::Matrix<double, 2, 3> numeric;
      for (int k = 0; k < 3; ++k) {
        const double h = 1e-6 * std::max(1.0, std::abs(p[k]));
        Eigen::Vector3d plus = p, minus = p;
        plus[k] += h;
        minus[k] -= h;
        Eigen::Vector2d up, um;
        ASSERT_TRUE(cam.Project(plus, &up));
        ASSERT_TRUE(cam.Project(minus, &um));
        numeric.col(k) = (up - um) / (2.0 * h);
      }
      const double scale = std::max(1.0, numeric.norm());
      ASSERT_LT((analytic - numeric).norm() / scale, 1e-6)
          << "point " << p.transpose() << "\nanalytic\n"
          << analytic << "\nnumeric\n"
          << numeric;
    }
  }
}

TEST(PinholeIntrinsicsTest, ProjectUnprojectAndJacobian) {
  const PinholeIntrinsics k{500.0, 505.0, 320.0, 240.0};
  std::mt19937 rng(14);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p = RandomPointInView(rng, 0.8);
    const Eigen::Vector2d px = k.Project(p);
    double templ[2];
    k.Project(p.data(), templ);
    EXPECT_DOUBLE_EQ(templ[0], px.x());
    EXPECT_DOUBLE_EQ(templ[1], px.y());
    const Eigen::Vector3d ray = k.Unproject(px);
    EXPECT_NEAR((ray * p.z() - p).norm(), 0.0, 1e-9);
    const Eigen::Matrix<double, 2, 3> analytic = k.ProjectJacobian(p);
    Eigen::Matrix<double, 2, 3> numeric;
    for (int c = 0; c < 3; ++c) {
      const double h = 1e-6 * std::max(1.0, std::abs(p[c]));
      Eigen::Vector3d plus = p, minus = p;
      plus[c] += h;
      minus[c] -= h;
      numeric.col(c) = (k.Project(plus) - k.Project(minus)) / (2.0 * h);
    }
    ASSERT_LT((analytic - numeric).norm() / std::max(1.0, numeric.norm()), 1e-6);
  }
  const Eigen::Matrix3d kk = k.K();
  EXPECT_DOUBLE_EQ(kk(0, 0), 500.0);
  EXPECT_DOUBLE_EQ(kk(1, 2), 240.0);
  EXPECT_DOUBLE_EQ(kk(2, 2), 1.0);
}

TEST(PinholeRadtanTest, UndistortPointsRoundTripAndAgreesWithOpenCv) {
  const PinholeRadtan cam = EurocLike();
  const PinholeIntrinsics k = cam.intrinsics();
  std::mt19937 rng(15);
  std::uniform_real_distribution<float> u(0.0f, 752.0f), v(0.0f, 480.0f);
  std::vector<cv::Point2f> distorted(2000);
  for (auto& p : distorted) p = {u(rng), v(rng)};
  std::vector<cv::Point2f> undistorted;
  cam.UndistortPoints(distorted, &undistorted);
  ASSERT_EQ(undistorted.size(), distorted.size());
  // Back through the pinhole and the distortion: the original pixel.
  for (std::size_t i = 0; i < distorted.size(); ++i) {
    const Eigen::Vector3d ray = k.Unproject({undistorted[i].x, undistorted[i].y});
    Eigen::Vector2d back;
    ASSERT_TRUE(cam.Project(ray, &back));
    EXPECT_NEAR(back.x(), distorted[i].x, 2e-3);
    EXPECT_NEAR(back.y(), distorted[i].y, 2e-3);
  }
  // An independent reference: OpenCV's iterative undistortion (P = K).
  const cv::Matx33d kmat(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const RadTanDistortion& d = cam.distortion();
  std::vector<cv::Point2f> reference;
  cv::undistortPoints(distorted, reference, kmat, std::vector<double>{d.k1, d.k2, d.p1, d.p2, d.k3},
                      cv::noArray(), kmat,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-9));
  for (std::size_t i = 0; i < distorted.size(); ++i) {
    EXPECT_NEAR(undistorted[i].x, reference[i].x, 0.05);
    EXPECT_NEAR(undistorted[i].y, reference[i].y, 0.05);
  }
  // In place works too.
  std::vector<cv::Point2f> in_place = distorted;
  cam.UndistortPoints(in_place, &in_place);
  for (std::size_t i = 0; i < distorted.size(); ++i) EXPECT_EQ(in_place[i], undistorted[i]);

  const auto t0 = std::chrono::steady_clock::now();
  constexpr int kRuns = 20;
  for (int r = 0; r < kRuns; ++r) cam.UndistortPoints(distorted, &undistorted);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[timing] UndistortPoints(2000 points): %.3f ms\n", ms / kRuns);
}

TEST(PinholeRadtanTest, UndistortKeyPointsKeepsAttributes) {
  const PinholeRadtan cam = EurocLike();
  std::vector<cv::KeyPoint> kps = {cv::KeyPoint(10.0f, 20.0f, 31.0f, 45.0f, 12.0f, 3),
                                   cv::KeyPoint(700.0f, 400.0f, 37.2f, 300.0f, 40.0f, 1)};
  std::vector<cv::KeyPoint> out;
  cam.UndistortKeyPoints(kps, &out);
  ASSERT_EQ(out.size(), 2u);
  std::vector<cv::Point2f> pts;
  cam.UndistortPoints({kps[0].pt, kps[1].pt}, &pts);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(out[i].pt, pts[i]);
    EXPECT_EQ(out[i].octave, kps[i].octave);
    EXPECT_EQ(out[i].angle, kps[i].angle);
    EXPECT_EQ(out[i].response, kps[i].response);
    EXPECT_EQ(out[i].size, kps[i].size);
  }
  // Barrel distortion: corners move outwards.
  EXPECT_LT(out[0].pt.x, 10.0f);
  EXPECT_LT(out[0].pt.y, 20.0f);
}

TEST(PinholeRadtanTest, UndistortedBounds) {
  const PinholeRadtan plain(640, 480, {500, 500, 320, 240}, {});
  EXPECT_FALSE(plain.has_distortion());
  EXPECT_DOUBLE_EQ(plain.undistorted_bounds().min_x, 0.0);
  EXPECT_DOUBLE_EQ(plain.undistorted_bounds().max_x, 640.0);
  EXPECT_DOUBLE_EQ(plain.undistorted_bounds().min_y, 0.0);
  EXPECT_DOUBLE_EQ(plain.undistorted_bounds().max_y, 480.0);

  // Barrel distortion: the undistorted image is larger than the raw one, and contains the
  // undistortion of every border pixel.
  const PinholeRadtan cam = EurocLike();
  EXPECT_TRUE(cam.has_distortion());
  const ImageBounds b = cam.undistorted_bounds();
  EXPECT_LT(b.min_x, 0.0);
  EXPECT_GT(b.max_x, 752.0);
  EXPECT_LT(b.min_y, 0.0);
  EXPECT_GT(b.max_y, 480.0);
  std::vector<cv::Point2f> border;
  for (int x = 0; x <= 752; x += 8)
    border.push_back(cv::Point2f(x, 0)), border.push_back(cv::Point2f(x, 480));
  for (int y = 0; y <= 480; y += 8)
    border.push_back(cv::Point2f(0, y)), border.push_back(cv::Point2f(752, y));
  cam.UndistortPoints(border, &border);
  for (const cv::Point2f& p : border) {
    EXPECT_GE(p.x, b.min_x - 1e-3);
    EXPECT_LE(p.x, b.max_x + 1e-3);
    EXPECT_GE(p.y, b.min_y - 1e-3);
    EXPECT_LE(p.y, b.max_y + 1e-3);
  }

  // Pincushion distortion: the side midpoints bound the region, not only the corners.
  const PinholeRadtan pin(640, 480, {400, 400, 320, 240}, {0.15, 0.0, 0.0, 0.0, 0.0});
  std::vector<cv::Point2f> mid = {
      {0.0f, 240.0f}, {640.0f, 240.0f}, {320.0f, 0.0f}, {320.0f, 480.0f}};
  pin.UndistortPoints(mid, &mid);
  const ImageBounds pb = pin.undistorted_bounds();
  EXPECT_LE(pb.min_x, mid[0].x + 1e-3);
  EXPECT_GE(pb.max_x, mid[1].x - 1e-3);
  EXPECT_LE(pb.min_y, mid[2].y + 1e-3);
  EXPECT_GE(pb.max_y, mid[3].y - 1e-3);
}

TEST(CameraOptionsTest, FactoryAndChecks) {
  CameraOptions options;
  options.width = 752;
  options.height = 480;
  options.fx = 458.654;
  options.fy = 457.296;
  options.cx = 367.215;
  options.cy = 248.375;
  options.k1 = -0.28340811;
  options.k2 = 0.07395907;
  const auto cam = MakeCamera(options);
  ASSERT_NE(cam, nullptr);
  EXPECT_EQ(cam->width(), 752);
  EXPECT_EQ(cam->height(), 480);
  EXPECT_EQ(cam->name(), "pinhole_radtan");
  EXPECT_DOUBLE_EQ(cam->intrinsics().fx, 458.654);
  EXPECT_TRUE(cam->has_distortion());

  auto expect_invalid = [&](auto mutate) {
    CameraOptions bad = options;
    mutate(bad);
    EXPECT_THROW(bad.Check(), ConfigError);
    EXPECT_THROW(MakeCamera(bad), ConfigError);
  };
  expect_invalid([](CameraOptions& o) { o.width = 0; });
  expect_invalid([](CameraOptions& o) { o.height = -5; });
  expect_invalid([](CameraOptions& o) { o.fx = 0.0; });
  expect_invalid([](CameraOptions& o) { o.fy = std::nan(""); });
  expect_invalid([](CameraOptions& o) { o.fps = 0.0; });
  expect_invalid([](CameraOptions& o) { o.colour = "yuv"; });
  expect_invalid([](CameraOptions& o) {
    o.k1 = 5.0;
    o.k2 = -40.0;
  });  // folds over the image
}

TEST(CameraOptionsTest, ReadsYamlStrictly) {
  CameraOptions options;
  ReadOptions(ParseYaml("width: 1226\nheight: 370\nfx: 707.0912\nfy: 707.0912\n"
                        "cx: 601.8873\ncy: 183.1104\nfps: 10\ncolour: gray\n",
                        "test"),
              "camera", &options);
  EXPECT_EQ(options.width, 1226);
  EXPECT_DOUBLE_EQ(options.cx, 601.8873);
  EXPECT_DOUBLE_EQ(options.k1, 0.0);
  EXPECT_THROW(ReadOptions(ParseYaml("fx: 700\nfocal: 3\n", "test"), "camera", &options),
               ConfigError);
  const std::string yaml = OptionsToYaml(options);
  EXPECT_NE(yaml.find("colour: gray"), std::string::npos);
  EXPECT_NE(yaml.find("k3:"), std::string::npos);
}

}  // namespace
}  // namespace evp::slam
