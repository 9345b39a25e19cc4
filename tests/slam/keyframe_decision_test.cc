#include "evp/slam/module/keyframe_decision.h"

#include <gtest/gtest.h>

namespace evp::slam {
namespace {

KeyFrameDecisionInput Base() {
  KeyFrameDecisionInput in;
  in.frames_since_keyframe = 3;
  in.num_keyframes = 5;
  in.mapping_idle = true;
  in.tracked_inliers = 100;
  in.reference_points = 200;
  return in;
}

TEST(KeyFrameDecision, WeakTrackingWithIdleMapperMakesAKeyFrame) {
  EXPECT_TRUE(ShouldInsertKeyFrame(Base(), KeyFrameDecisionOptions()));
}

TEST(KeyFrameDecision, StrongTrackingDoesNot) {
  auto in = Base();
  in.tracked_inliers = 190;  // >= 0.9 * 200
  EXPECT_FALSE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions()));
  in.tracked_inliers = 179;
  EXPECT_TRUE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions()));
}

TEST(KeyFrameDecision, TooFewInliersDoesNot) {
  auto in = Base();
  in.tracked_inliers = 15;
  EXPECT_FALSE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions()));
  in.tracked_inliers = 16;
  EXPECT_TRUE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions()));
}

TEST(KeyFrameDecision, BusyMapperDefersAndMinFramesWaits) {
  auto in = Base();
  in.mapping_idle = false;
  EXPECT_FALSE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions()));
  in.frames_since_keyframe = 50;
  EXPECT_FALSE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions())) << "monocular: only when idle";
  KeyFrameDecisionOptions o;
  o.min_frames = 5;
  in = Base();
  EXPECT_FALSE(ShouldInsertKeyFrame(in, o));
  in.frames_since_keyframe = 5;
  EXPECT_TRUE(ShouldInsertKeyFrame(in, o));
}

// ORB-SLAM2 interrupts a busy mapper's bundle adjustment only when a keyframe is due by
// max_frames (c1a), not as soon as min_frames allows one: interrupting after min_frames (2)
// cut nearly every local BA short in async mode (69 of 76 on the rendered long flight), the map
// thinned out and tracking was lost mid-row.
TEST(KeyFrameDecision, BusyMapperIsInterruptedOnlyWhenAKeyFrameIsDue) {
  const KeyFrameDecisionOptions o;  // min_frames 2, max_frames 10
  auto in = Base();
  in.mapping_idle = false;
  in.frames_since_keyframe = o.min_frames;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kNone);
  in.frames_since_keyframe = o.max_frames - 1;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kNone);
  in.frames_since_keyframe = o.max_frames;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kInterruptMapping);
  in.tracked_inliers = 190;  // strong tracking: nothing to do even when due
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kNone);
  in.tracked_inliers = 100;
  in.mapping_idle = true;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kInsert);
}

TEST(KeyFrameDecision, RightAfterRelocalizationWaitsInABigMap) {
  auto in = Base();
  in.num_keyframes = 50;
  in.frames_since_relocalization = 2;
  EXPECT_FALSE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions()));
  in.num_keyframes = 5;  // small map: go ahead
  EXPECT_TRUE(ShouldInsertKeyFrame(in, KeyFrameDecisionOptions()));
}

TEST(KeyFrameDecision, MinObservationsRelaxedForTinyMap) {
  KeyFrameDecisionOptions o;
  EXPECT_EQ(KeyFrameMinObservations(2, o), 2);
  EXPECT_EQ(KeyFrameMinObservations(3, o), 3);
}

TEST(KeyFrameDecision, BaselineRuleWaitsForParallaxUnlessTrackingCollapsesOrOneIsDue) {
  KeyFrameDecisionOptions o;
  o.min_baseline_depth_ratio = 0.02;
  auto in = Base();                 // weak: 150 < 0.9 * 200, mapper idle, min_frames passed
  in.tracked_inliers = 150;
  in.baseline_depth_ratio = 0.019;  // not moved enough
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kNone);
  in.baseline_depth_ratio = 0.021;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kInsert);
  in.baseline_depth_ratio = 0.0;    // in place, but tracking below collapse_ratio (0.5 * 200)
  in.tracked_inliers = 99;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kInsert);
  in.tracked_inliers = 150;         // in place, weak, and max_frames passed: due
  in.frames_since_keyframe = o.max_frames;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kInsert);
  o.min_baseline_depth_ratio = 0;   // off: the ORB-SLAM2 rule
  in.frames_since_keyframe = 3;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kInsert);
  in.baseline_depth_ratio = std::numeric_limits<double>::infinity();  // unknown counts as moved
  o.min_baseline_depth_ratio = 0.02;
  EXPECT_EQ(DecideKeyFrame(in, o), KeyFrameAction::kInsert);
}

TEST(KeyFrameDecision, OptionsChecked) {
  KeyFrameDecisionOptions o;
  o.reference_ratio = 1.5;
  EXPECT_THROW(o.Check(), ConfigError);
  o = KeyFrameDecisionOptions();
  o.min_baseline_depth_ratio = -0.01;
  EXPECT_THROW(o.Check(), ConfigError);
  o = KeyFrameDecisionOptions();
  o.collapse_ratio = 0.95;  // above reference_ratio (0.9)
  EXPECT_THROW(o.Check(), ConfigError);
}

}  // namespace
}  // namespace evp::slam
