#include "evp/camera/pipeline.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "test_images.h"

namespace evp::camera {
namespace {

double Psnr(const cv::Mat& a, const cv::Mat& b) { return cv::PSNR(a, b); }

TEST(Pipeline, ResizesToDefault640x380GrayJpeg) {
  ImagePipeline p{ImageOptions{}};
  const cv::Mat in = test::MakeImage(1241, 376, 3, 1);
  EncodedImage out;
  std::string err;
  ASSERT_TRUE(p.Process(in, &out, &err)) << err;
  EXPECT_EQ(out.width, 640);
  EXPECT_EQ(out.height, 380);
  EXPECT_EQ(out.row_stride, 0);
  EXPECT_EQ(out.pixel_format, PixelFormat::kGray8);
  EXPECT_EQ(out.compression, Compression::kJpeg);
  ASSERT_GT(out.data.size(), 4u);
  EXPECT_EQ(out.data[0], 0xFF);
  EXPECT_EQ(out.data[1], 0xD8);  // JPEG SOI
  const cv::Mat decoded = DecodeImage(out);
  ASSERT_EQ(decoded.type(), CV_8UC1);
  cv::Mat expected;
  cv::cvtColor(in, expected, cv::COLOR_BGR2GRAY);
  cv::resize(expected, expected, cv::Size(640, 380), 0, 0, cv::INTER_LINEAR);
  EXPECT_GT(Psnr(decoded, expected), 25.0);
}

TEST(Pipeline, RawBgrAndRgbRows) {
  ImageOptions o;
  o.width = 32;
  o.height = 24;
  o.colour = "bgr";
  o.compression = "raw";
  ImagePipeline p(o);
  const cv::Mat in = test::MakeImage(32, 24, 3, 2);
  EncodedImage out;
  std::string err;
  ASSERT_TRUE(p.Process(in, &out, &err));
  EXPECT_EQ(out.row_stride, 96);
  ASSERT_EQ(out.data.size(), 96u * 24u);
  EXPECT_EQ(cv::norm(DecodeImage(out), in, cv::NORM_INF), 0.0);
  o.colour = "rgb";
  p.Configure(o);
  ASSERT_TRUE(p.Process(in, &out, &err));
  EXPECT_EQ(out.pixel_format, PixelFormat::kRgb8);
  const cv::Vec3b bgr = in.at<cv::Vec3b>(5, 7);
  const uint8_t* px = out.data.data() + 5 * out.row_stride + 7 * 3;
  EXPECT_EQ(px[0], bgr[2]);
  EXPECT_EQ(px[2], bgr[0]);
  // Gray input to colour output.
  o.colour = "bgr";
  p.Configure(o);
  ASSERT_TRUE(p.Process(test::MakeImage(64, 48, 1, 3), &out, &err));
  EXPECT_EQ(out.width, 32);
  EXPECT_EQ(out.row_stride, 96);
}

TEST(Pipeline, QualityChangesSizeAndZeroSizeKeepsSource) {
  ImageOptions o;
  o.width = 0;
  o.height = 0;
  o.jpeg_quality = 95;
  ImagePipeline p(o);
  const cv::Mat in = test::MakeImage(300, 200, 1, 4);
  EncodedImage hi, lo;
  std::string err;
  ASSERT_TRUE(p.Process(in, &hi, &err));
  EXPECT_EQ(hi.width, 300);
  EXPECT_EQ(hi.height, 200);
  o.jpeg_quality = 20;
  p.Configure(o);
  ASSERT_TRUE(p.Process(in, &lo, &err));
  EXPECT_LT(lo.data.size() * 2, hi.data.size());
}

TEST(Pipeline, BadOptionsAndBadInput) {
  ImageOptions o;
  o.colour = "rgb";  // with jpeg
  EXPECT_THROW(ImagePipeline{o}, ConfigError);
  o = ImageOptions{};
  ImagePipeline p(o);
  for (auto change : std::vector<std::function<void(ImageOptions&)>>{
           [](ImageOptions& x) { x.jpeg_quality = 0; }, [](ImageOptions& x) { x.jpeg_quality = 101; },
           [](ImageOptions& x) { x.width = 0; }, [](ImageOptions& x) { x.colour = "yuv"; },
           [](ImageOptions& x) { x.compression = "png"; }}) {
    ImageOptions bad;
    change(bad);
    EXPECT_THROW(p.Configure(bad), ConfigError);
  }
  EXPECT_EQ(p.options().jpeg_quality, 90);  // unchanged after the refusals
  EncodedImage out;
  std::string err;
  EXPECT_FALSE(p.Process(cv::Mat(), &out, &err));
  EXPECT_FALSE(p.Process(cv::Mat(10, 10, CV_32FC1, cv::Scalar(0)), &out, &err));
  EXPECT_FALSE(err.empty());
}

TEST(Pacer, SchedulesFramesAtTheRate) {
  Pacer pacer(100.0);  // 10 ms
  EXPECT_EQ(pacer.NextDelayUs(1000000), 0);       // first frame now, next due at +10 ms
  EXPECT_EQ(pacer.NextDelayUs(1002000), 8000);    // 2 ms later: wait 8 ms
  EXPECT_EQ(pacer.NextDelayUs(1020000), 0);       // due at 1.020 s: now
  EXPECT_EQ(pacer.NextDelayUs(1021000), 9000);    // next at 1.030 s
  EXPECT_EQ(pacer.NextDelayUs(1100000), 0);       // far behind: schedule restarts
  EXPECT_EQ(pacer.NextDelayUs(1101000), 9000);    // no burst to catch up
  pacer.SetRate(0);
  EXPECT_EQ(pacer.NextDelayUs(1101000), 0);
  EXPECT_EQ(pacer.NextDelayUs(1101001), 0);
}

}  // namespace
}  // namespace evp::camera
