#include "evp/transport/validate.h"

#include <gtest/gtest.h>

#include <cmath>

namespace evp::transport {
namespace {

evp::image_t RawGray(int w, int h) {
  evp::image_t img{};
  img.width = w;
  img.height = h;
  img.row_stride = w;
  img.pixel_format = evp::image_t::PIXEL_GRAY8;
  img.compression = evp::image_t::COMPRESSION_RAW;
  img.data.assign(static_cast<std::size_t>(w * h), 0);
  img.size = w * h;
  return img;
}

TEST(Validate, Images) {
  EXPECT_FALSE(Validate(RawGray(4, 3)).has_value());
  evp::image_t img = RawGray(4, 3);
  img.height = 4;  // data no longer matches the dimensions
  EXPECT_EQ(Validate(img).value_or(""), "bad_size");
  img = RawGray(4, 3);
  img.row_stride = 2;
  EXPECT_EQ(Validate(img).value_or(""), "bad_stride");
  img = RawGray(4, 3);
  img.pixel_format = 9;
  EXPECT_EQ(Validate(img).value_or(""), "bad_pixel_format");
  img = RawGray(4, 3);
  img.width = 0;
  EXPECT_EQ(Validate(img).value_or(""), "bad_dimensions");
  img = RawGray(4, 3);
  img.compression = 7;
  EXPECT_EQ(Validate(img).value_or(""), "bad_compression");
  img = RawGray(4, 3);
  img.header.utime = -5;
  EXPECT_EQ(Validate(img).value_or(""), "bad_time");
}

TEST(Validate, PoseQuaternionAndNan) {
  evp::pose_t p{};
  p.tracking_state = evp::pose_t::STATE_OK;
  p.orientation_wxyz[0] = 1.0;
  EXPECT_FALSE(Validate(p).has_value());
  p.orientation_wxyz[0] = 0.5;
  EXPECT_EQ(Validate(p).value_or(""), "bad_quaternion");
  p.orientation_wxyz[0] = 1.0;
  p.position_m[2] = INFINITY;
  EXPECT_EQ(Validate(p).value_or(""), "nan");
  p.tracking_state = evp::pose_t::STATE_LOST;  // an invalid pose carries no geometry
  EXPECT_FALSE(Validate(p).has_value());
  p.tracking_state = 42;
  EXPECT_EQ(Validate(p).value_or(""), "bad_state");
}

TEST(Validate, TelemetryNeedsAttitude) {
  evp::telemetry_t t{};
  t.attitude_wxyz[0] = 1.0;
  t.range_m = std::nan("");  // a missing reading is allowed
  EXPECT_FALSE(Validate(t).has_value());
  t.attitude_wxyz[1] = std::nan("");
  EXPECT_EQ(Validate(t).value_or(""), "nan");
}

TEST(Validate, MissionCommandsAreOnlyCheckedForStructure) {
  evp::mission_cmd_t cmd{};
  cmd.type = 99;  // unknown type: the receiver refuses it with a reason, not the transport
  EXPECT_FALSE(Validate(cmd).has_value());
}

}  // namespace
}  // namespace evp::transport
