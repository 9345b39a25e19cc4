// Map bookkeeping: ids, observations both ways, covisibility, spanning tree, culling.
#include "evp/slam/data/map.h"

#include <gtest/gtest.h>

#include <random>

#include "evp/slam/module/map_cleaner.h"

namespace evp::slam {
namespace {

// A keyframe with n keypoints at given pyramid levels and random descriptors.
std::unique_ptr<KeyFrame> MakeKeyFrame(int n, std::mt19937* rng, int level = 0,
                                       double x = 0.0) {
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc(n, 32, CV_8U);
  for (int i = 0; i < n; ++i) {
    kps.emplace_back(cv::Point2f(10.0f + i % 50, 10.0f + i / 50), 31.0f, -1.0f, 0.0f, level);
    for (int b = 0; b < 32; ++b) desc.at<uint8_t>(i, b) = static_cast<uint8_t>((*rng)() & 0xff);
  }
  auto f = std::make_shared<Features>(kps, desc, ScaleLevels::Make(8, 1.2),
                                      PinholeIntrinsics{500, 500, 320, 240},
                                      ImageBounds{0, 640, 0, 480});
  auto kf = std::make_unique<KeyFrame>();
  kf->features = f;
  kf->cam_from_world.translation() = Eigen::Vector3d(-x, 0, 0);
  return kf;
}

TEST(Map, IdsAreSequentialAndNeverReused) {
  std::mt19937 rng(1);
  Map map;
  const KeyFrameId a = map.AddKeyFrame(MakeKeyFrame(10, &rng));
  const KeyFrameId b = map.AddKeyFrame(MakeKeyFrame(10, &rng));
  EXPECT_EQ(a.value, 0);
  EXPECT_EQ(b.value, 1);
  EXPECT_EQ(map.root(), a);
  const MapPointId p = map.AddMapPoint({0, 0, 5}, a);
  const MapPointId q = map.AddMapPoint({0, 0, 5}, a);
  EXPECT_NE(p, q);
  map.EraseMapPoint(p);
  EXPECT_FALSE(map.HasPoint(p));
  EXPECT_GT(map.AddMapPoint({0, 0, 5}, a).value, q.value);
  EXPECT_TRUE(map.HasKeyFrame(b));
  EXPECT_FALSE(map.EraseKeyFrame(a)) << "the root keyframe must stay";
  EXPECT_TRUE(map.EraseKeyFrame(b));
  EXPECT_EQ(map.AddKeyFrame(MakeKeyFrame(10, &rng)).value, 2);
}

TEST(Map, ObservationsBothWaysAndPointErasedBelowTwo) {
  std::mt19937 rng(2);
  Map map;
  const KeyFrameId a = map.AddKeyFrame(MakeKeyFrame(5, &rng));
  const KeyFrameId b = map.AddKeyFrame(MakeKeyFrame(5, &rng));
  const MapPointId p = map.AddMapPoint({0, 0, 5}, a);
  map.AddObservation(a, 3, p);
  map.AddObservation(b, 1, p);
  EXPECT_EQ(map.keyframe(a)->points[3], p);
  EXPECT_EQ(map.point(p)->observations.at(b), 1);
  map.UpdatePoint(p);
  EXPECT_FALSE(map.point(p)->descriptor.empty());
  EXPECT_GT(map.point(p)->max_distance, map.point(p)->min_distance);
  map.EraseObservation(b, p);
  EXPECT_FALSE(map.HasPoint(p)) << "a point seen by a single keyframe is erased";
  EXPECT_FALSE(map.keyframe(a)->points[3].valid());
}

TEST(Map, ReplaceMergesObservations) {
  std::mt19937 rng(3);
  Map map;
  const KeyFrameId a = map.AddKeyFrame(MakeKeyFrame(5, &rng));
  const KeyFrameId b = map.AddKeyFrame(MakeKeyFrame(5, &rng));
  const KeyFrameId c = map.AddKeyFrame(MakeKeyFrame(5, &rng));
  const MapPointId p = map.AddMapPoint({0, 0, 5}, a);
  const MapPointId q = map.AddMapPoint({0, 0, 5}, b);
  map.AddObservation(a, 0, p);
  map.AddObservation(c, 0, p);
  map.AddObservation(b, 0, q);
  map.AddObservation(c, 1, q);
  map.ReplaceMapPoint(p, q);
  EXPECT_FALSE(map.HasPoint(p));
  EXPECT_EQ(map.point(q)->NumObservations(), 3);  // a, b, c (c already saw q)
  EXPECT_EQ(map.keyframe(a)->points[0], q);
  EXPECT_FALSE(map.keyframe(c)->points[0].valid());
  EXPECT_EQ(map.keyframe(c)->points[1], q);
}

// kf i sees points [10 i, 10 i + shared) of a common pool.
TEST(Map, CovisibilityWeightsOrderAndThreshold) {
  std::mt19937 rng(4);
  Map map(15);
  const KeyFrameId a = map.AddKeyFrame(MakeKeyFrame(100, &rng));
  const KeyFrameId b = map.AddKeyFrame(MakeKeyFrame(100, &rng));
  const KeyFrameId c = map.AddKeyFrame(MakeKeyFrame(100, &rng));
  const KeyFrameId d = map.AddKeyFrame(MakeKeyFrame(100, &rng));
  for (int i = 0; i < 60; ++i) {
    const MapPointId p = map.AddMapPoint({0.0, 0.0, 5.0 + i}, a);
    map.AddObservation(a, i, p);
    if (i < 40) map.AddObservation(b, i, p);  // a-b: 40
    if (i < 20) map.AddObservation(c, i, p);  // a-c: 20, b-c: 20
    if (i < 10) map.AddObservation(d, i, p);  // 10: below the threshold
  }
  for (KeyFrameId k : {a, b, c, d}) map.UpdateConnections(k);
  const KeyFrame* ka = map.keyframe(a);
  // d shares only 10 points, below the threshold, but keeps its best edge (to a, both ways).
  ASSERT_EQ(ka->ordered_covisibles.size(), 3u);
  EXPECT_EQ(ka->ordered_covisibles[0], b);
  EXPECT_EQ(ka->ordered_covisibles[1], c);
  EXPECT_EQ(ka->ordered_covisibles[2], d);
  EXPECT_EQ(ka->covisibility.at(d), 10);
  EXPECT_EQ(map.keyframe(b)->covisibility.count(d), 0u);
  EXPECT_EQ(ka->covisibility.at(b), 40);
  EXPECT_EQ(map.keyframe(b)->covisibility.at(a), 40);
  EXPECT_EQ(map.BestCovisibles(a, 1), std::vector<KeyFrameId>{b});
  // d has no edge >= 15 but keeps its best one (weight 10, ties broken by lowest id).
  EXPECT_EQ(map.keyframe(d)->covisibility.size(), 1u);
  EXPECT_EQ(map.keyframe(b)->parent, a);
  EXPECT_EQ(map.keyframe(c)->parent, a);
  EXPECT_EQ(map.TrackedPoints(a, 3), 20);

  // Erasing b: a loses the edge, c stays attached to a.
  ASSERT_TRUE(map.EraseKeyFrame(b));
  EXPECT_EQ(map.keyframe(a)->covisibility.count(b), 0u);
  EXPECT_EQ(map.keyframe(c)->parent, a);
  EXPECT_EQ(map.point(map.keyframe(a)->points[0])->NumObservations(), 3);  // a, c, d
}

TEST(Map, ErasedKeyFramePoseResolvesThroughParent) {
  std::mt19937 rng(5);
  Map map;
  const KeyFrameId a = map.AddKeyFrame(MakeKeyFrame(30, &rng, 0, 0.0));
  const KeyFrameId b = map.AddKeyFrame(MakeKeyFrame(30, &rng, 0, 1.0));
  for (int i = 0; i < 20; ++i) {
    const MapPointId p = map.AddMapPoint({0.0, 0.0, 5.0}, a);
    map.AddObservation(a, i, p);
    map.AddObservation(b, i, p);
  }
  map.UpdateConnections(b);
  const Eigen::Isometry3d b_pose = map.keyframe(b)->cam_from_world;
  ASSERT_TRUE(map.EraseKeyFrame(b));
  Eigen::Isometry3d resolved;
  ASSERT_TRUE(map.ResolveCamFromWorld(b, &resolved));
  EXPECT_TRUE(resolved.isApprox(b_pose));
  // A similarity applied to the map moves erased poses with it.
  map.Transform(2.0, Eigen::Isometry3d::Identity());
  ASSERT_TRUE(map.ResolveCamFromWorld(b, &resolved));
  EXPECT_NEAR(resolved.translation().x(), -2.0, 1e-12);
  EXPECT_FALSE(map.ResolveCamFromWorld(KeyFrameId(77), &resolved));
}

TEST(MapCleaner, CullsRecentPointsSeenInTooFewKeyFramesOrRarelyFound) {
  std::mt19937 rng(6);
  Map map;
  std::vector<KeyFrameId> kfs;
  for (int i = 0; i < 4; ++i) kfs.push_back(map.AddKeyFrame(MakeKeyFrame(10, &rng)));
  // p: created at kf0, seen by kf0, kf1 only. q: seen by 3. r: seen by 3 but rarely found.
  const MapPointId p = map.AddMapPoint({0, 0, 5}, kfs[0]);
  const MapPointId q = map.AddMapPoint({0, 0, 5}, kfs[0]);
  const MapPointId r = map.AddMapPoint({0, 0, 5}, kfs[0]);
  for (int k = 0; k < 3; ++k) {
    if (k < 2) map.AddObservation(kfs[k], 0, p);
    map.AddObservation(kfs[k], 1, q);
    map.AddObservation(kfs[k], 2, r);
  }
  map.mutable_point(r)->visible = 10;
  map.mutable_point(r)->found = 2;
  std::vector<MapPointId> recent = {p, q, r};
  CullingOptions o;
  // At kf1, p is not yet judged on its observation count (grace of 2 keyframes).
  EXPECT_EQ(CullRecentPoints(&map, &recent, kfs[1], o), 1);  // only r (found ratio 0.2)
  EXPECT_TRUE(map.HasPoint(p));
  EXPECT_FALSE(map.HasPoint(r));
  EXPECT_EQ(CullRecentPoints(&map, &recent, kfs[2], o), 1);  // p: 2 observations after 2 kfs
  EXPECT_FALSE(map.HasPoint(p));
  EXPECT_TRUE(map.HasPoint(q));
  ASSERT_EQ(recent.size(), 1u);
  EXPECT_EQ(CullRecentPoints(&map, &recent, kfs[3], o), 0);
  EXPECT_TRUE(recent.empty()) << "q survived 3 keyframes and leaves the recent list";
  EXPECT_TRUE(map.HasPoint(q));
}

TEST(MapCleaner, CullsKeyFrameWhosePointsOthersSee) {
  std::mt19937 rng(7);
  Map map;
  // kf0 root, kf1..kf4 (kf4 current). 50 points seen by kf0, kf2, kf3, kf4: kf2 and kf3 are
  // redundant (3 other observers each). kf1 has 50 points seen only by kf4 too.
  std::vector<KeyFrameId> kfs;
  for (int i = 0; i < 5; ++i) kfs.push_back(map.AddKeyFrame(MakeKeyFrame(120, &rng)));
  for (int i = 0; i < 50; ++i) {
    const MapPointId p = map.AddMapPoint({0.0, 0.0, 5.0 + i}, kfs[0]);
    for (int k : {0, 2, 3, 4}) map.AddObservation(kfs[k], i, p);
  }
  for (int i = 50; i < 100; ++i) {
    const MapPointId p = map.AddMapPoint({0.0, 0.0, 5.0 + i}, kfs[1]);
    map.AddObservation(kfs[1], i, p);
    map.AddObservation(kfs[4], i, p);
  }
  for (KeyFrameId k : kfs) map.UpdateConnections(k);
  CullingOptions o;
  const auto redundant = FindRedundantKeyFrames(map, kfs[4], o);
  EXPECT_EQ(redundant, (std::vector<KeyFrameId>{kfs[2], kfs[3]}));
  // Erasing kf2 first leaves kf3's points with 2 other observers: kf3 stays.
  EXPECT_EQ(CullRedundantKeyFrames(&map, kfs[4], o), 1);
  EXPECT_FALSE(map.HasKeyFrame(kfs[2]));
  EXPECT_TRUE(map.HasKeyFrame(kfs[3])) << "after kf2 went, kf3's points have only 2 other observers";
  EXPECT_TRUE(map.HasKeyFrame(kfs[0]));
  EXPECT_TRUE(map.HasKeyFrame(kfs[1]));
}

TEST(MapCleaner, CoarserObservationsDoNotMakeAKeyFrameRedundant) {
  std::mt19937 rng(8);
  Map map;
  std::vector<KeyFrameId> kfs;
  kfs.push_back(map.AddKeyFrame(MakeKeyFrame(60, &rng, 0)));
  kfs.push_back(map.AddKeyFrame(MakeKeyFrame(60, &rng, 0)));  // fine level
  for (int i = 0; i < 4; ++i) kfs.push_back(map.AddKeyFrame(MakeKeyFrame(60, &rng, 3)));
  for (int i = 0; i < 50; ++i) {
    const MapPointId p = map.AddMapPoint({0.0, 0.0, 5.0 + i}, kfs[0]);
    for (KeyFrameId k : kfs) map.AddObservation(k, i, p);
  }
  for (KeyFrameId k : kfs) map.UpdateConnections(k);
  const auto redundant = FindRedundantKeyFrames(map, kfs[5], CullingOptions());
  // kf1 (level 0) is seen by others only at level 3 besides kf0: not redundant.
  EXPECT_EQ(std::count(redundant.begin(), redundant.end(), kfs[1]), 0);
  EXPECT_EQ(std::count(redundant.begin(), redundant.end(), kfs[2]), 1);
}

}  // namespace
}  // namespace evp::slam
