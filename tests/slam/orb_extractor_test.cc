#include "evp/slam/feature/orb_extractor.h"

#include <gtest/gtest.h>

#include <numeric>
#include <opencv2/imgproc.hpp>

#include "evp/common/options.h"
#include "texture_util.h"

namespace evp::slam {
namespace {

using testing::MakeTexture;

void ExpectValidOutput(const OrbExtractor& orb, const cv::Mat& image,
                       const std::vector<cv::KeyPoint>& kps, const cv::Mat& desc) {
  ASSERT_EQ(desc.rows, static_cast<int>(kps.size()));
  ASSERT_EQ(desc.cols, kOrbDescriptorBytes);
  ASSERT_EQ(desc.type(), CV_8U);
  int prev_level = 0;
  for (const cv::KeyPoint& kp : kps) {
    ASSERT_GE(kp.octave, prev_level);  // ordered by level
    prev_level = kp.octave;
    ASSERT_LT(kp.octave, orb.num_levels());
    // At least edge_threshold level pixels from the border, in level-0 pixels.
    const float margin = (orb.options().edge_threshold - 1) * orb.scale_factors()[kp.octave];
    EXPECT_GE(kp.pt.x, margin - 1.0f);
    EXPECT_GE(kp.pt.y, margin - 1.0f);
    EXPECT_LE(kp.pt.x, image.cols - margin);
    EXPECT_LE(kp.pt.y, image.rows - margin);
    EXPECT_GE(kp.angle, 0.0f);
    EXPECT_LT(kp.angle, 360.0f);
    EXPECT_FLOAT_EQ(kp.size, orb.options().patch_size * orb.scale_factors()[kp.octave]);
    EXPECT_GT(kp.response, 0.0f);
  }
}

TEST(OrbOptionsTest, ChecksAndYaml) {
  OrbOptions ok;
  EXPECT_NO_THROW(ok.Check());
  auto expect_invalid = [](auto mutate) {
    OrbOptions bad;
    mutate(bad);
    EXPECT_THROW(bad.Check(), ConfigError);
    EXPECT_THROW(OrbExtractor{bad}, ConfigError);
  };
  expect_invalid([](OrbOptions& o) { o.num_features = 0; });
  expect_invalid([](OrbOptions& o) { o.scale_factor = 1.0; });
  expect_invalid([](OrbOptions& o) { o.num_levels = 0; });
  expect_invalid([](OrbOptions& o) { o.fast_threshold_min = 30; });  // > initial
  expect_invalid([](OrbOptions& o) { o.patch_size = 30; });
  expect_invalid([](OrbOptions& o) { o.edge_threshold = 10; });
  expect_invalid([](OrbOptions& o) { o.blur_kernel_size = 4; });

  OrbOptions read;
  ReadOptions(ParseYaml("num_features: 2000\nnum_levels: 4\n", "test"), "orb", &read);
  EXPECT_EQ(read.num_features, 2000);
  EXPECT_EQ(read.num_levels, 4);
  EXPECT_THROW(ReadOptions(ParseYaml("nfeatures: 10\n", "test"), "orb", &read), ConfigError);
}

TEST(OrbExtractorTest, ScaleTablesAndQuotas) {
  OrbExtractor orb(OrbOptions{});
  ASSERT_EQ(orb.num_levels(), 8);
  ASSERT_EQ(orb.scale_factors().size(), 8u);
  EXPECT_FLOAT_EQ(orb.scale_factors()[0], 1.0f);
  for (int l = 1; l < 8; ++l) {
    EXPECT_NEAR(orb.scale_factors()[l], orb.scale_factors()[l - 1] * 1.2f, 1e-5);
    EXPECT_NEAR(orb.inv_scale_factors()[l] * orb.scale_factors()[l], 1.0f, 1e-6);
    EXPECT_NEAR(orb.level_sigma2()[l], orb.scale_factors()[l] * orb.scale_factors()[l], 1e-5);
    EXPECT_NEAR(orb.inv_level_sigma2()[l] * orb.level_sigma2()[l], 1.0f, 1e-6);
  }
  const std::vector<int>& q = orb.features_per_level();
  EXPECT_EQ(std::accumulate(q.begin(), q.end(), 0), 1000);
  // Geometric: each level gets about 1/1.2 of the previous one (ORB-SLAM2: 217 at level 0).
  EXPECT_NEAR(q[0], 217, 1);
  for (int l = 1; l + 1 < 8; ++l) EXPECT_NEAR(q[l], q[l - 1] / 1.2, 1.0);

  const ScaleLevels& s = orb.scale_levels();
  EXPECT_EQ(s.PredictLevel(10.0, 10.0), 0);
  EXPECT_EQ(s.PredictLevel(10.0 / 1.1, 10.0), 1);  // ratio 1.1 -> ceil(0.52) = 1
  EXPECT_EQ(s.PredictLevel(10.0 / 1.3, 10.0), 2);  // log(1.3)/log(1.2) = 1.44 -> 2
  EXPECT_EQ(s.PredictLevel(0.01, 10.0), 7);        // clamped
  EXPECT_EQ(s.PredictLevel(100.0, 10.0), 0);       // clamped
}

TEST(OrbExtractorTest, CountNearConfiguredOnTexture) {
  const cv::Mat image = MakeTexture(640, 480, 21);
  for (int n : {500, 1000, 2000}) {
    OrbOptions options;
    options.num_features = n;
    OrbExtractor orb(options);
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    std::string error;
    ASSERT_TRUE(orb.Extract(image, &kps, &desc, &error)) << error;
    ExpectValidOutput(orb, image, kps, desc);
    EXPECT_GE(static_cast<int>(kps.size()), 0.9 * n) << n;
    EXPECT_LE(static_cast<int>(kps.size()), 1.1 * n) << n;
    // Every level contributes.
    std::vector<int> per_level(orb.num_levels(), 0);
    for (const auto& kp : kps) ++per_level[kp.octave];
    for (int l = 0; l < orb.num_levels(); ++l) EXPECT_GT(per_level[l], 0) << "level " << l;
  }
}

TEST(OrbExtractorTest, SpreadsOverTheImage) {
  const cv::Mat image = MakeTexture(640, 480, 22);
  // A strong-contrast blob in one corner must not attract every feature.
  cv::Mat img = image.clone();
  cv::Mat corner = img(cv::Rect(0, 0, 160, 120));
  cv::Mat hard = MakeTexture(160, 120, 99);
  cv::threshold(hard, corner, 128, 255, cv::THRESH_BINARY);
  OrbExtractor orb(OrbOptions{});
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  ASSERT_TRUE(orb.Extract(img, &kps, &desc));
  int cells[4][4] = {};
  for (const auto& kp : kps) {
    ++cells[std::min(3, static_cast<int>(kp.pt.y / 120))]
           [std::min(3, static_cast<int>(kp.pt.x / 160))];
  }
  const double mean = kps.size() / 16.0;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      EXPECT_GT(cells[r][c], 0.25 * mean) << "cell " << r << "," << c;
      EXPECT_LT(cells[r][c], 3.0 * mean) << "cell " << r << "," << c;
    }
  }
}

TEST(OrbExtractorTest, LowTextureCellsUseTheMinimumThreshold) {
  // A faint texture (contrast below the initial FAST threshold) only yields corners through
  // the minimum-threshold retry.
  cv::Mat faint;
  MakeTexture(320, 240, 23).convertTo(faint, CV_8U, 0.12, 110);
  OrbOptions options;
  options.num_features = 300;
  OrbExtractor with_retry(options);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  ASSERT_TRUE(with_retry.Extract(faint, &kps, &desc));
  const std::size_t retried = kps.size();
  options.fast_threshold_min = options.fast_threshold_initial;
  OrbExtractor without_retry(options);
  ASSERT_TRUE(without_retry.Extract(faint, &kps, &desc));
  EXPECT_GT(retried, 2 * kps.size() + 20);
}

TEST(OrbExtractorTest, Deterministic) {
  const cv::Mat image = MakeTexture(640, 480, 24);
  OrbExtractor a(OrbOptions{}), b(OrbOptions{});
  std::vector<cv::KeyPoint> k1, k2, k3;
  cv::Mat d1, d2, d3;
  ASSERT_TRUE(a.Extract(image, &k1, &d1));
  ASSERT_TRUE(a.Extract(image, &k2, &d2));
  ASSERT_TRUE(b.Extract(image, &k3, &d3));
  for (const auto* other : {&k2, &k3}) {
    ASSERT_EQ(k1.size(), other->size());
    for (std::size_t i = 0; i < k1.size(); ++i) {
      EXPECT_EQ(k1[i].pt, (*other)[i].pt);
      EXPECT_EQ(k1[i].angle, (*other)[i].angle);
      EXPECT_EQ(k1[i].octave, (*other)[i].octave);
      EXPECT_EQ(k1[i].response, (*other)[i].response);
    }
  }
  EXPECT_EQ(cv::norm(d1, d2, cv::NORM_HAMMING), 0.0);
  EXPECT_EQ(cv::norm(d1, d3, cv::NORM_HAMMING), 0.0);
}

TEST(OrbExtractorTest, WorksWithOneLevel) {
  const cv::Mat image = MakeTexture(640, 480, 25);
  OrbOptions options;
  options.num_levels = 1;
  options.num_features = 800;
  OrbExtractor orb(options);
  EXPECT_EQ(orb.features_per_level(), std::vector<int>{800});
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  ASSERT_TRUE(orb.Extract(image, &kps, &desc));
  ExpectValidOutput(orb, image, kps, desc);
  EXPECT_GE(kps.size(), 720u);
  EXPECT_LE(kps.size(), 800u);
  for (const auto& kp : kps) EXPECT_EQ(kp.octave, 0);
}

TEST(OrbExtractorTest, AcceptsRoiWithStride) {
  const cv::Mat big = MakeTexture(800, 600, 26);
  const cv::Mat roi = big(cv::Rect(50, 40, 640, 480));
  OrbExtractor orb(OrbOptions{});
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  ASSERT_TRUE(orb.Extract(roi, &k1, &d1));
  ASSERT_TRUE(orb.Extract(roi.clone(), &k2, &d2));
  ASSERT_EQ(k1.size(), k2.size());
  EXPECT_EQ(cv::norm(d1, d2, cv::NORM_HAMMING), 0.0);
}

TEST(OrbExtractorTest, RejectsBadImagesWithAClearError) {
  OrbExtractor orb(OrbOptions{});
  std::vector<cv::KeyPoint> kps = {cv::KeyPoint(1, 1, 1)};
  cv::Mat desc(3, 32, CV_8U);
  std::string error;

  EXPECT_FALSE(orb.Extract(cv::Mat(), &kps, &desc, &error));
  EXPECT_NE(error.find("empty"), std::string::npos) << error;
  EXPECT_TRUE(kps.empty());
  EXPECT_EQ(desc.rows, 0);

  const cv::Mat colour(480, 640, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_FALSE(orb.Extract(colour, &kps, &desc, &error));
  EXPECT_NE(error.find("CV_8UC1"), std::string::npos) << error;

  const cv::Mat floats(480, 640, CV_32F, cv::Scalar(0.5));
  EXPECT_FALSE(orb.Extract(floats, &kps, &desc, &error));
  EXPECT_NE(error.find("CV_8UC1"), std::string::npos) << error;

  const cv::Mat tiny(20, 500, CV_8U, cv::Scalar(7));
  EXPECT_FALSE(orb.Extract(tiny, &kps, &desc, &error));
  EXPECT_NE(error.find("smaller"), std::string::npos) << error;
  EXPECT_FALSE(orb.Extract(tiny, &kps, &desc));  // no error string wanted: still no crash

  // Smallest accepted image and a featureless one: success with few or no features.
  const cv::Mat small = MakeTexture(orb.min_image_size(), orb.min_image_size(), 27);
  EXPECT_TRUE(orb.Extract(small, &kps, &desc, &error)) << error;
  EXPECT_EQ(desc.rows, static_cast<int>(kps.size()));
  const cv::Mat flat(480, 640, CV_8U, cv::Scalar(128));
  EXPECT_TRUE(orb.Extract(flat, &kps, &desc, &error));
  EXPECT_TRUE(kps.empty());
  EXPECT_EQ(desc.rows, 0);
  EXPECT_EQ(desc.cols, kOrbDescriptorBytes);
}

TEST(OrbExtractorTest, KittiImageIfAvailable) {
  const cv::Mat image = testing::LoadSharedGray("kitti07/image_0/000000.png");
  if (image.empty()) GTEST_SKIP() << "kitti07 not found under $EVP_SHARED_DATA";
  OrbOptions options;
  options.num_features = 2000;
  OrbExtractor orb(options);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  ASSERT_TRUE(orb.Extract(image, &kps, &desc));
  ExpectValidOutput(orb, image, kps, desc);
  EXPECT_GE(kps.size(), 1800u);
  EXPECT_LE(kps.size(), 2200u);
}

}  // namespace
}  // namespace evp::slam
