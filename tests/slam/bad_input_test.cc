// Bad input at the Slam boundary: rejected with a reason, counted, never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "evp/slam/system/slam.h"

namespace evp::slam {
namespace {

SlamOptions Options() {
  SlamOptions o;
  o.camera.width = 320;
  o.camera.height = 240;
  o.camera.fx = o.camera.fy = 250;
  o.camera.cx = 160;
  o.camera.cy = 120;
  o.orb.num_features = 300;
  return o;
}

cv::Mat Noise(int w, int h, int type = CV_8UC1) {
  cv::Mat m(h, w, type);
  cv::randu(m, 0, 255);
  return m;
}

TEST(BadInput, ImagesRejectedWithReason) {
  cv::theRNG().state = 7;
  Slam slam(Options());
  TrackResult r = slam.TrackImage(cv::Mat(), 1000);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reject_reason.find("empty"), std::string::npos);
  r = slam.TrackImage(Noise(640, 480), 2000);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reject_reason.find("640x480"), std::string::npos) << r.reject_reason;
  r = slam.TrackImage(Noise(320, 240, CV_16UC1), 3000);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reject_reason.find("type"), std::string::npos);
  r = slam.TrackImage(cv::Mat(240, 320, CV_32FC1, cv::Scalar(0.5)), 4000);
  EXPECT_FALSE(r.accepted);
  r = slam.TrackImage(Noise(320, 240, CV_8UC4), 4500);
  EXPECT_FALSE(r.accepted);
  // A good image, then time going backwards or repeating.
  r = slam.TrackImage(Noise(320, 240), 5000);
  EXPECT_TRUE(r.accepted) << r.reject_reason;
  r = slam.TrackImage(Noise(320, 240), 4000);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reject_reason.find("not after"), std::string::npos);
  r = slam.TrackImage(Noise(320, 240), 5000);
  EXPECT_FALSE(r.accepted);
  // Colour accepted (converted).
  r = slam.TrackImage(Noise(320, 240, CV_8UC3), 6000);
  EXPECT_TRUE(r.accepted) << r.reject_reason;
  EXPECT_EQ(slam.counters().Get("rejected.image.empty"), 1);
  EXPECT_EQ(slam.counters().Get("rejected.image.size"), 1);
  EXPECT_EQ(slam.counters().Get("rejected.image.type"), 3);
  EXPECT_EQ(slam.counters().Get("rejected.image.time"), 2);
  // A flat image (no features) is accepted and simply does not initialise.
  r = slam.TrackImage(cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)), 7000);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.state, TrackingState::kInitializing);
  EXPECT_FALSE(r.pose_valid);
}

TEST(BadInput, TelemetryRejected) {
  Slam slam(Options());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Telemetry t;
  t.utime_us = 100;
  t.range_m = 10;
  t.attitude_valid = true;
  t.world_from_body = Eigen::Quaterniond(nan, 0, 0, 0);
  std::string why;
  EXPECT_FALSE(slam.AddTelemetry(t, &why));
  EXPECT_NE(why.find("finite"), std::string::npos);
  t.world_from_body = Eigen::Quaterniond(2, 0, 0, 0);
  EXPECT_FALSE(slam.AddTelemetry(t, &why));
  t.world_from_body = Eigen::Quaterniond::Identity();
  t.range_m = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(slam.AddTelemetry(t, &why));
  t.range_m = nan;  // NaN range = no reading: accepted
  EXPECT_TRUE(slam.AddTelemetry(t, &why)) << why;
  t.range_m = 10;
  t.utime_us = 50;  // backwards
  EXPECT_FALSE(slam.AddTelemetry(t, &why));
  EXPECT_EQ(slam.counters().Get("rejected.telemetry"), 4);
}

TEST(BadInput, OptionsRejected) {
  SlamOptions o = Options();
  o.threading = "parallel";
  EXPECT_THROW(Slam s(o), ConfigError);
  o = Options();
  o.camera.fx = -1;
  EXPECT_THROW(Slam s(o), ConfigError);
  o = Options();
  o.world.body_from_camera = {1, 0, 0, 0, 1, 0, 0, 0, 2};
  EXPECT_THROW(Slam s(o), ConfigError);
}

}  // namespace
}  // namespace evp::slam
