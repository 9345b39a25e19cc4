// Relocalisation over the whole map with the keyframe database (bag of words): a rendered
// flight is mapped, tracking is lost on black frames, and the camera comes back over ground
// mapped long before (not among the recent keyframes the local relocalisation tries).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "evp/slam/system/slam.h"
#include "rendered_flight.h"

namespace evp::slam {
namespace {

struct Outcome {
  int relocalized_at = -1;          // index into the revisit frames, -1 = never
  double position_error_m = 1e9;    // relocalised position vs the first pass's, m
  int64_t bow_relocalizations = 0;
  int64_t resets = 0;
  int tracked_revisit = 0;
};

// Maps frames [0, mapped), loses tracking on 3 black frames, then flies frames
// [revisit_from, revisit_from + revisit) again (later times).
Outcome RunRevisit(const test::RenderedFlight& f, bool place, int mapped, int revisit_from,
            int revisit) {
  SlamOptions o = f.Options();
  o.place.enabled = place;
  o.loop.enabled = false;  // relocalisation alone
  Slam slam(o);
  std::vector<std::optional<Eigen::Vector3d>> first_pass(f.images.size());
  int64_t t = 0;
  for (int i = 0; i < mapped; ++i) {
    EXPECT_TRUE(slam.AddTelemetry(f.TelemetryAt(i)));
    const TrackResult r = slam.TrackImage(f.images[i], f.utime_us[i]);
    if (r.pose_valid) first_pass[i] = r.world_from_camera.translation();
    t = f.utime_us[i];
  }
  EXPECT_TRUE(first_pass[mapped - 1].has_value()) << "the mapping pass lost tracking";
  std::printf("mapped %d frames: %d keyframes\n", mapped, slam.Snapshot()->keyframes.size() > 0 ? static_cast<int>(slam.Snapshot()->keyframes.size()) : 0);
  const cv::Mat black = cv::Mat::zeros(f.images[0].size(), CV_8UC1);
  for (int k = 0; k < 3; ++k) {
    t += 100000;
    const TrackResult r = slam.TrackImage(black, t);
    EXPECT_FALSE(r.pose_valid);
  }
  Outcome out;
  for (int k = 0; k < revisit; ++k) {
    const int i = revisit_from + k;
    t += 100000;
    slam::Telemetry tel = f.TelemetryAt(i);
    tel.utime_us = t;
    EXPECT_TRUE(slam.AddTelemetry(tel));
    const TrackResult r = slam.TrackImage(f.images[i], t);
    if (std::getenv("EVP_TEST_VERBOSE")) {
      std::printf("revisit %d (frame %d): %s %s tracked %d\n", k, i, ToString(r.state),
                  r.method.c_str(), r.tracked_features);
    }
    out.tracked_revisit += r.pose_valid;
    if (r.state == TrackingState::kRelocalized && out.relocalized_at < 0) {
      out.relocalized_at = k;
      if (first_pass[i]) out.position_error_m = (r.world_from_camera.translation() - *first_pass[i]).norm();
    }
  }
  out.bow_relocalizations = slam.counters().Get("tracking.relocalizations.bow");
  out.resets = slam.counters().Get("resets");
  return out;
}

class RelocalizationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { flight_ = new test::RenderedFlight(test::RenderedFlight::Make(250)); }
  static void TearDownTestSuite() { delete flight_; }
  static test::RenderedFlight* flight_;
};
test::RenderedFlight* RelocalizationTest::flight_ = nullptr;

TEST_F(RelocalizationTest, BagOfWordsRelocalizesOverOldGroundWithoutReset) {
  // Frame 20 is about 34 m behind frame 249; the image spans about 11 m along the track.
  const Outcome on = RunRevisit(*flight_, true, 250, 20, 12);
  std::printf("BoW: relocalised at revisit frame %d, %.3f m from the first pass, %d/12 tracked\n",
              on.relocalized_at, on.position_error_m, on.tracked_revisit);
  EXPECT_GE(on.relocalized_at, 0);
  EXPECT_LE(on.relocalized_at, 2);
  EXPECT_LT(on.position_error_m, 0.15);
  EXPECT_GE(on.bow_relocalizations, 1);
  EXPECT_EQ(on.resets, 0);
  EXPECT_GE(on.tracked_revisit, 9);
}

TEST_F(RelocalizationTest, LocalCandidatesAloneCannot) {
  // The same run without the database: only recent keyframes are tried, none sees that ground.
  const Outcome off = RunRevisit(*flight_, false, 250, 20, 12);
  std::printf("local only: relocalised at revisit frame %d\n", off.relocalized_at);
  EXPECT_LT(off.relocalized_at, 0);
  EXPECT_EQ(off.bow_relocalizations, 0);
}

}  // namespace
}  // namespace evp::slam
