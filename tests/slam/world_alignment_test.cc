// WorldAligner: the attitude check of an initial map's rotation.
#include "evp/slam/system/world_alignment.h"

#include <gtest/gtest.h>

#include <cmath>

namespace evp::slam {
namespace {

Telemetry Sample(int64_t utime_us, const Eigen::Quaterniond& world_from_body) {
  Telemetry t;
  t.utime_us = utime_us;
  t.range_m = 10.0;
  t.attitude_valid = true;
  t.world_from_body = world_from_body;
  return t;
}

Eigen::Matrix3d BodyFromCamera(const WorldOptions& o) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = o.body_from_camera[3 * r + c];
  }
  return m;
}

TEST(WorldAligner, RotationErrorComparesVisionWithAttitude) {
  WorldOptions o;
  WorldAligner aligner(o);
  // Level, then pitched 12 deg nose down and yawed 5 deg: the pitch-over into cruise.
  const Eigen::Quaterniond q1 = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond q2(Eigen::AngleAxisd(5.0 * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(12.0 * M_PI / 180, Eigen::Vector3d::UnitY()));
  std::string why;
  ASSERT_TRUE(aligner.Add(Sample(1'000'000, q1), &why)) << why;
  ASSERT_TRUE(aligner.Add(Sample(1'500'000, q2), &why)) << why;
  const Eigen::Matrix3d bc = BodyFromCamera(o);
  const Eigen::Matrix3d truth =
      (q2.toRotationMatrix() * bc).transpose() * (q1.toRotationMatrix() * bc);  // cam2_from_cam1
  const auto same = aligner.RotationErrorDeg(1'000'000, 1'500'000, truth);
  ASSERT_TRUE(same.has_value());
  EXPECT_LT(*same, 1e-6);
  // A wrong two-view solution: off by 8 deg about the camera's x axis.
  const Eigen::Matrix3d wrong = Eigen::AngleAxisd(8.0 * M_PI / 180, Eigen::Vector3d::UnitX()) * truth;
  const auto off = aligner.RotationErrorDeg(1'000'000, 1'500'000, wrong);
  ASSERT_TRUE(off.has_value());
  EXPECT_NEAR(*off, 8.0, 1e-6);
  // No attitude near a keyframe's time: no verdict.
  EXPECT_FALSE(aligner.RotationErrorDeg(1'000'000, 9'000'000, truth).has_value());
  Telemetry no_attitude = Sample(2'000'000, q1);
  no_attitude.attitude_valid = false;
  ASSERT_TRUE(aligner.Add(no_attitude, &why)) << why;
  EXPECT_FALSE(aligner.RotationErrorDeg(1'000'000, 2'000'000, truth).has_value());
}

}  // namespace
}  // namespace evp::slam
