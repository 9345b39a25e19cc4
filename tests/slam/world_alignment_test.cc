// WorldAligner: the attitude check of an initial map's rotation; scale-drift correction.
#include "evp/slam/system/world_alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "evp/common/stats.h"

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

// A level flight along x at 10 m over flat ground (world z = 0 at -10 m): keyframe k at
// x = k, each with 40 ground points under it that it and the next keyframe observe, the
// points hanging on the keyframe that made them.
struct GroundFlight {
  Map map;
  std::vector<KeyFrameId> kfs;
  explicit GroundFlight(int n, const Eigen::Matrix3d& cam_from_world_rotation) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-4.0, 4.0);
    const int kPoints = 40;
    for (int k = 0; k < n; ++k) {
      auto kf = std::make_unique<KeyFrame>();
      kf->utime_us = 1'000'000 + 100'000 * k;
      kf->cam_from_world.linear() = cam_from_world_rotation;
      kf->cam_from_world.translation() = -(cam_from_world_rotation * Eigen::Vector3d(k, 0, 0));
      std::vector<cv::KeyPoint> keypoints(2 * kPoints, cv::KeyPoint(100.0f, 100.0f, 31.0f));
      kf->features = std::make_shared<Features>(
          keypoints, cv::Mat::zeros(2 * kPoints, 32, CV_8U), ScaleLevels::Make(8, 1.2),
          PinholeIntrinsics{500, 500, 320, 190}, ImageBounds{0, 640, 0, 380});
      kfs.push_back(map.AddKeyFrame(std::move(kf)));
    }
    for (int k = 0; k < n; ++k) {
      for (int i = 0; i < kPoints; ++i) {
        const MapPointId p = map.AddMapPoint({k + 0.1 * u(rng), u(rng), -10.0}, kfs[k]);
        map.AddObservation(kfs[k], i, p);
        if (k + 1 < n) map.AddObservation(kfs[k + 1], kPoints + i, p);
      }
    }
    for (KeyFrameId id : kfs) map.UpdateConnections(id);
  }
  double HeightOver(KeyFrameId id) const {
    const KeyFrame* kf = map.keyframe(id);
    std::vector<double> h;
    for (MapPointId p : kf->points) {
      if (p.valid()) h.push_back(kf->CenterInWorld().z() - map.point(p)->position_in_world.z());
    }
    return Median(h);
  }
};

TEST(WorldAligner, ScaleDriftIsCorrectedWhereTheMapDriftedAndTheOriginStays) {
  WorldOptions o;
  o.drift_min_error = 0.03;
  o.drift_gain = 1.0;
  WorldAligner aligner(o);
  // Level body: the downward camera's world_from_cam is body_from_camera.
  const Eigen::Matrix3d cam_from_world = BodyFromCamera(o).transpose();
  GroundFlight f(8, cam_from_world);
  std::string why;
  for (int k = 0; k < 8; ++k) {
    Telemetry t = Sample(1'000'000 + 100'000 * k, Eigen::Quaterniond::Identity());
    t.range_m = k < 7 ? 10.0 : 10.5;  // keyframe 7 finds the map 5 % too small
    ASSERT_TRUE(aligner.Add(t, &why)) << why;
  }
  const auto aligned = aligner.Align(&f.map);
  ASSERT_TRUE(aligned.has_value());
  EXPECT_NEAR(aligned->scale, 1.0, 1e-9);
  std::vector<Eigen::Vector3d> before;
  for (KeyFrameId id : f.kfs) before.push_back(f.map.keyframe(id)->CenterInWorld());
  // Within the dead band: nothing changes.
  EXPECT_FALSE(aligner.CorrectDrift(&f.map, f.kfs[6]).has_value());
  const auto ramp = aligner.CorrectDrift(&f.map, f.kfs[7]);
  ASSERT_TRUE(ramp.has_value());
  EXPECT_NEAR(ramp->scale, 1.05, 1e-9);
  // Keyframe 7 sees its own points and keyframe 6's: that neighbourhood is rescaled whole,
  // the ramp runs from the previous correction (the root at alignment) to it.
  EXPECT_EQ(ramp->full_from, f.kfs[6]);
  EXPECT_EQ(ramp->anchor, f.kfs[0]);
  EXPECT_NEAR(f.HeightOver(f.kfs[7]), 10.5, 1e-9);
  for (const auto& [id, mp] : f.map.points()) {
    if (mp->reference_keyframe != f.kfs[6]) continue;
    EXPECT_NEAR(f.map.keyframe(f.kfs[6])->CenterInWorld().z() - mp->position_in_world.z(), 10.5, 1e-9);
  }
  // The root stays at the origin; the spacing grows from 1 m towards 1.05 m along the ramp.
  EXPECT_LT(f.map.keyframe(f.kfs[0])->CenterInWorld().norm(), 1e-12);
  double previous_step = 1.0;
  for (int k = 1; k < 8; ++k) {
    const Eigen::Vector3d c = f.map.keyframe(f.kfs[k])->CenterInWorld();
    const double step = c.x() - f.map.keyframe(f.kfs[k - 1])->CenterInWorld().x();
    EXPECT_NEAR(step, ramp->ScaleOf(f.kfs[k]), 1e-9) << "keyframe " << k;
    EXPECT_GT(step, previous_step - 1e-12);
    EXPECT_NEAR(c.z(), before[k].z(), 1e-9);  // level flight stays level
    previous_step = step;
  }
  EXPECT_NEAR(ramp->ScaleOf(f.kfs[6]), 1.05, 1e-12);
  EXPECT_NEAR(ramp->ScaleOf(f.kfs[3]), std::pow(1.05, 0.5), 1e-12);
  // The current keyframe's motion is the similarity handed to the tracker.
  const Eigen::Vector3d moved =
      ramp->at_current.scale * before[7] + ramp->at_current.new_from_old.translation();
  EXPECT_LT((moved - f.map.keyframe(f.kfs[7])->CenterInWorld()).norm(), 1e-9);
  // Rotations are untouched, and a keyframe is not corrected twice.
  for (KeyFrameId id : f.kfs) {
    EXPECT_TRUE(f.map.keyframe(id)->cam_from_world.linear().isApprox(cam_from_world, 1e-12));
  }
  EXPECT_FALSE(aligner.CorrectDrift(&f.map, f.kfs[7]).has_value());
}

TEST(WorldAligner, ANeighbourhoodReachingTheRootRescalesTheWholeMapAboutIt) {
  WorldOptions o;
  o.drift_min_error = 0.03;
  o.drift_gain = 0.5;
  WorldAligner aligner(o);
  GroundFlight f(2, BodyFromCamera(o).transpose());
  std::string why;
  Telemetry t0 = Sample(1'000'000, Eigen::Quaterniond::Identity());
  Telemetry t1 = Sample(1'100'000, Eigen::Quaterniond::Identity());
  t1.range_m = 9.0;  // the map is 10 % too large
  ASSERT_TRUE(aligner.Add(t0, &why)) << why;
  ASSERT_TRUE(aligner.Add(t1, &why)) << why;
  ASSERT_TRUE(aligner.Align(&f.map).has_value());
  const auto ramp = aligner.CorrectDrift(&f.map, f.kfs[1]);
  ASSERT_TRUE(ramp.has_value());
  EXPECT_NEAR(ramp->scale, std::sqrt(0.9), 1e-12);  // half the log error
  EXPECT_EQ(ramp->full_from, f.kfs[0]);
  EXPECT_LT(f.map.keyframe(f.kfs[0])->CenterInWorld().norm(), 1e-12);
  EXPECT_NEAR(f.HeightOver(f.kfs[0]), 10.0 * std::sqrt(0.9), 1e-9);
  EXPECT_NEAR(f.map.keyframe(f.kfs[1])->CenterInWorld().x(), std::sqrt(0.9), 1e-9);
  // Without alignment, or with the correction off, the map is left alone.
  WorldAligner unaligned(o);
  EXPECT_FALSE(unaligned.CorrectDrift(&f.map, f.kfs[1]).has_value());
}

}  // namespace
}  // namespace evp::slam
