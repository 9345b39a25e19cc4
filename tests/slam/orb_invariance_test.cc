// Orientation and descriptor invariance of the ORB extractor: an image matched to a rotated
// and scaled copy of itself.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "evp/slam/feature/orb_extractor.h"
#include "evp/slam/match/brute_force_matcher.h"
#include "texture_util.h"

namespace evp::slam {
namespace {

struct WarpResult {
  int matches = 0;           // ratio-test matches
  int correct = 0;           // of which land within tolerance of the warped position
  int angle_consistent = 0;  // of the correct ones, angle change within 10 deg of the rotation
  double mean_angle_error_deg = 0.0;
};

// Rotates `image` by `angle_deg` (counter-clockwise on screen) and scales it by `scale` about
// its centre, extracts features in both, matches them brute force and checks them against the
// known warp.
WarpResult MatchWarped(const cv::Mat& image, double angle_deg, double scale) {
  const cv::Point2f centre(image.cols / 2.0f, image.rows / 2.0f);
  const cv::Mat a = cv::getRotationMatrix2D(centre, angle_deg, scale);  // 2x3, CV_64F
  cv::Mat warped;
  cv::warpAffine(image, warped, a, image.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);

  OrbOptions options;
  options.num_features = 1500;
  OrbExtractor orb(options);
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  EXPECT_TRUE(orb.Extract(image, &k1, &d1));
  EXPECT_TRUE(orb.Extract(warped, &k2, &d2));

  MatcherOptions mo;
  mo.brute_force_check_orientation = false;  // judge the raw descriptor quality
  mo.th_low = 64;
  std::vector<int> matches;
  WarpResult r;
  r.matches = MatchBruteForce(mo, FeatureView(k1, d1), {}, FeatureView(k2, d2), &matches);
  double angle_error_sum = 0.0;
  for (std::size_t i = 0; i < k1.size(); ++i) {
    if (matches[i] < 0) continue;
    const cv::Point2f& p = k1[i].pt;
    const cv::Point2f expected(static_cast<float>(a.at<double>(0, 0) * p.x +
                                                  a.at<double>(0, 1) * p.y + a.at<double>(0, 2)),
                               static_cast<float>(a.at<double>(1, 0) * p.x +
                                                  a.at<double>(1, 1) * p.y + a.at<double>(1, 2)));
    const cv::KeyPoint& q = k2[matches[i]];
    const float tolerance = 2.0f * orb.scale_factors()[q.octave] + 1.0f;
    if (cv::norm(q.pt - expected) > tolerance) continue;
    ++r.correct;
    // The keypoint direction (cos, sin) of image 1 maps through the linear part of the warp.
    const double rad = k1[i].angle * CV_PI / 180.0;
    const double dx = a.at<double>(0, 0) * std::cos(rad) + a.at<double>(0, 1) * std::sin(rad);
    const double dy = a.at<double>(1, 0) * std::cos(rad) + a.at<double>(1, 1) * std::sin(rad);
    const double expected_angle = std::atan2(dy, dx) * 180.0 / CV_PI;
    double err = std::fmod(q.angle - expected_angle + 720.0, 360.0);
    if (err > 180.0) err = 360.0 - err;
    angle_error_sum += err;
    if (err < 10.0) ++r.angle_consistent;
  }
  r.mean_angle_error_deg = r.correct > 0 ? angle_error_sum / r.correct : 180.0;
  return r;
}

cv::Mat TestImage() {
  cv::Mat t = testing::LoadSharedGray("textures/farmland_mixed_boruszyn_img_4858.jpg");
  if (!t.empty()) {
    cv::Mat resized;
    cv::resize(t, resized, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
    return resized;
  }
  return testing::MakeTexture(640, 480, 41);
}

TEST(OrbInvarianceTest, Identity) {
  const WarpResult r = MatchWarped(TestImage(), 0.0, 1.0);
  EXPECT_GT(r.correct, 1000);
  EXPECT_GT(r.correct, 0.97 * r.matches);
  EXPECT_LT(r.mean_angle_error_deg, 0.01);
}

TEST(OrbInvarianceTest, RotatedThirtyDegreesAndScaled) {
  for (const cv::Mat& image : {TestImage(), testing::MakeTexture(640, 480, 42)}) {
    const WarpResult r = MatchWarped(image, 30.0, 1.2);
    std::printf(
        "rot 30 scale 1.2: %d matches, %d correct, %d angle-consistent, mean angle error %.2f "
        "deg\n",
        r.matches, r.correct, r.angle_consistent, r.mean_angle_error_deg);
    EXPECT_GT(r.correct, 200);
    EXPECT_GT(r.correct, 0.8 * r.matches);
    EXPECT_GT(r.angle_consistent, 0.9 * r.correct);
    EXPECT_LT(r.mean_angle_error_deg, 5.0);
  }
}

TEST(OrbInvarianceTest, RotationsAllAroundTheCircle) {
  const cv::Mat image = TestImage();
  for (double angle : {60.0, 90.0, 135.0, 180.0, 250.0}) {
    const WarpResult r = MatchWarped(image, angle, 1.0);
    std::printf("rot %.0f: %d matches, %d correct, mean angle error %.2f deg\n", angle, r.matches,
                r.correct, r.mean_angle_error_deg);
    EXPECT_GT(r.correct, 200) << angle;
    EXPECT_GT(r.correct, 0.8 * r.matches) << angle;
    EXPECT_LT(r.mean_angle_error_deg, 5.0) << angle;
  }
}

TEST(OrbInvarianceTest, RotationHistogramKeepsTheTrueRotation) {
  // With the rotation check on, nearly all surviving matches agree with the warp.
  const cv::Mat image = TestImage();
  const cv::Point2f centre(image.cols / 2.0f, image.rows / 2.0f);
  const cv::Mat a = cv::getRotationMatrix2D(centre, 30.0, 1.2);
  cv::Mat warped;
  cv::warpAffine(image, warped, a, image.size());
  OrbExtractor orb(OrbOptions{});
  std::vector<cv::KeyPoint> k1, k2;
  cv::Mat d1, d2;
  ASSERT_TRUE(orb.Extract(image, &k1, &d1));
  ASSERT_TRUE(orb.Extract(warped, &k2, &d2));
  MatcherOptions mo;
  std::vector<int> matches;
  const int n = MatchBruteForce(mo, FeatureView(k1, d1), {}, FeatureView(k2, d2), &matches);
  int correct = 0;
  for (std::size_t i = 0; i < k1.size(); ++i) {
    if (matches[i] < 0) continue;
    const cv::Point2f& p = k1[i].pt;
    const cv::Point2f e(static_cast<float>(a.at<double>(0, 0) * p.x + a.at<double>(0, 1) * p.y +
                                           a.at<double>(0, 2)),
                        static_cast<float>(a.at<double>(1, 0) * p.x + a.at<double>(1, 1) * p.y +
                                           a.at<double>(1, 2)));
    if (cv::norm(k2[matches[i]].pt - e) < 2.0f * orb.scale_factors()[k2[matches[i]].octave] + 1.0f)
      ++correct;
  }
  EXPECT_GT(n, 150);
  EXPECT_GT(correct, 0.9 * n);
}

}  // namespace
}  // namespace evp::slam
