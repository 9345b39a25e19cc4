// ViewerModel on synthetic messages: error pairing, link events, acks, bounds, rates.
#include "evp/gui/viewer_model.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "circle_flight.h"
#include "evp/common/channels.h"
#include "evp/mission_cmd_t.hpp"

namespace evp::gui {
namespace {

constexpr int64_t kT0 = 1700000000000000;  // a wall time, microseconds

evp::pose_t PoseAt(int64_t utime, double x, int8_t state = evp::pose_t::STATE_OK) {
  evp::pose_t p{};
  p.header.utime = utime;
  p.header.frame_id = "world";
  p.frame_convention = evp::pose_t::FRAME_WORLD_METRIC;
  p.position_m[0] = x;
  p.orientation_wxyz[0] = 1.0;
  p.tracking_state = state;
  return p;
}

evp::body_state_t TruthAt(int64_t utime, double x) {
  evp::body_state_t b{};
  b.header.utime = utime;
  b.camera_position_m[0] = x;
  b.position_m[0] = x;
  b.orientation_wxyz[0] = 1.0;
  b.camera_orientation_wxyz[0] = 1.0;
  return b;
}

std::vector<LinkEvent> EventsOf(const ViewerSnapshot& s, LinkEvent::Kind kind) {
  std::vector<LinkEvent> out;
  for (const auto& e : s.events) {
    if (e.kind == kind) out.push_back(e);
  }
  return out;
}

TEST(ViewerModel, ErrorAgainstTruthNearestInTime) {
  ViewerModel m;
  // Truth every 10 ms at x = 100 * t_s (1 m per 10 ms).
  for (int i = 0; i <= 10; ++i) m.OnGroundTruth(TruthAt(kT0 + i * 10000, i * 1.0), kT0 + i * 10000);
  // Pose at 34 ms: nearest truth is 30 ms (x = 3); estimate x = 3.5 -> error 0.5.
  m.OnPose(PoseAt(kT0 + 34000, 3.5), kT0 + 40000);
  // Pose at 36 ms: nearest truth is 40 ms (x = 4); estimate x = 3.0 -> error 1.0, dt +4 ms.
  m.OnPose(PoseAt(kT0 + 36000, 3.0), kT0 + 41000);
  auto s = m.Snapshot(kT0 + 50000);
  ASSERT_EQ(s->errors.size(), 2u);
  EXPECT_NEAR(s->errors[0].error_m, 0.5, 1e-9);
  EXPECT_NEAR(s->errors[0].delta_m[0], 0.5, 1e-9);
  EXPECT_NEAR(s->errors[0].dt_s, -0.004, 1e-9);
  EXPECT_NEAR(s->errors[1].error_m, 1.0, 1e-9);
  EXPECT_NEAR(s->errors[1].dt_s, 0.004, 1e-9);
  EXPECT_TRUE(s->pose_metric);
}

TEST(ViewerModel, PoseBeforeItsTruthIsPairedWhenTruthArrives) {
  ViewerModel m;
  m.OnGroundTruth(TruthAt(kT0, 0.0), kT0);
  m.OnPose(PoseAt(kT0 + 19000, 2.0), kT0 + 20000);  // newest truth is older: must wait
  EXPECT_TRUE(m.Snapshot(kT0 + 20000)->errors.empty());
  m.OnGroundTruth(TruthAt(kT0 + 20000, 2.25), kT0 + 21000);  // 1 ms away, nearer than 19 ms
  auto s = m.Snapshot(kT0 + 22000);
  ASSERT_EQ(s->errors.size(), 1u);
  EXPECT_NEAR(s->errors[0].error_m, 0.25, 1e-9);
}

TEST(ViewerModel, NoErrorWhenTruthTooFarInTime) {
  ViewerModelOptions o;
  o.truth_match_max_dt_s = 0.05;
  ViewerModel m(o);
  m.OnGroundTruth(TruthAt(kT0, 0.0), kT0);
  m.OnGroundTruth(TruthAt(kT0 + 1000000, 0.0), kT0 + 1000000);
  m.OnPose(PoseAt(kT0 + 500000, 1.0), kT0 + 1000001);  // 0.5 s from either truth
  auto s = m.Snapshot(kT0 + 1100000);
  EXPECT_TRUE(s->errors.empty());
  EXPECT_EQ(s->estimate.size(), 1u);
}

TEST(ViewerModel, InvalidPosesAreNotDrawnOrCompared) {
  ViewerModel m;
  m.OnGroundTruth(TruthAt(kT0, 0.0), kT0);
  m.OnPose(PoseAt(kT0, 5.0, evp::pose_t::STATE_LOST), kT0);
  m.OnPose(PoseAt(kT0, 5.0, evp::pose_t::STATE_INITIALIZING), kT0);
  auto s = m.Snapshot(kT0);
  EXPECT_TRUE(s->estimate.empty());
  EXPECT_TRUE(s->errors.empty());
  EXPECT_FALSE(s->has_pose);
  EXPECT_EQ(s->tracking_state, evp::pose_t::STATE_INITIALIZING);
}

TEST(ViewerModel, UpToScalePoseIsShownUnaligned) {
  ViewerModel m;
  m.OnGroundTruth(TruthAt(kT0, 10.0), kT0);
  auto p = PoseAt(kT0, 0.1);
  p.frame_convention = evp::pose_t::FRAME_FIRST_CAMERA_UP_TO_SCALE;
  p.header.frame_id = "first_camera";
  m.OnPose(p, kT0);
  auto s = m.Snapshot(kT0);
  EXPECT_FALSE(s->pose_metric);
  ASSERT_EQ(s->estimate.size(), 1u);
  EXPECT_DOUBLE_EQ(s->estimate[0].position_m[0], 0.1);  // as received: no alignment applied
  ASSERT_EQ(s->errors.size(), 1u);
  EXPECT_NEAR(s->errors[0].error_m, 9.9, 1e-9);  // unaligned difference
}

TEST(ViewerModel, FirstMessagePerChannelIsAnEvent) {
  ViewerModel m;
  m.OnGroundTruth(TruthAt(kT0, 0), kT0);
  m.OnGroundTruth(TruthAt(kT0 + 10000, 0), kT0 + 10000);
  m.OnPose(PoseAt(kT0, 0), kT0 + 20000);
  auto s = m.Snapshot(kT0 + 30000);
  auto first = EventsOf(*s, LinkEvent::Kind::kFirstMessage);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[0].channel, channels::kGroundTruth);
  EXPECT_EQ(first[1].channel, channels::kPose);
}

TEST(ViewerModel, GapOnPoseIsLinkLostThenBack) {
  ViewerModel m;  // gap threshold 0.5 s
  int64_t t = kT0;
  for (int i = 0; i < 10; ++i, t += 100000) m.OnPose(PoseAt(t, 0), t);  // 10 Hz
  m.Tick(t + 300000);                                                   // 0.4 s silent: not yet
  EXPECT_TRUE(EventsOf(*m.Snapshot(t + 300000), LinkEvent::Kind::kLinkLost).empty());
  m.Tick(t + 500000);  // 0.6 s silent
  auto s = m.Snapshot(t + 500000);
  auto lost = EventsOf(*s, LinkEvent::Kind::kLinkLost);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].channel, channels::kPose);
  EXPECT_TRUE(lost[0].alarming());
  EXPECT_TRUE(s->channels.at(channels::kPose).lost);
  m.Tick(t + 900000);  // still silent: no second "lost"
  m.OnPose(PoseAt(t + 1000000, 0), t + 1000000);
  s = m.Snapshot(t + 1000000);
  EXPECT_EQ(EventsOf(*s, LinkEvent::Kind::kLinkLost).size(), 1u);
  auto back = EventsOf(*s, LinkEvent::Kind::kLinkBack);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].channel, channels::kPose);
  EXPECT_NE(back[0].text.find("1.1 s"), std::string::npos) << back[0].text;
  EXPECT_FALSE(s->channels.at(channels::kPose).lost);
}

TEST(ViewerModel, GapIsDetectedOnArrivalWithoutTick) {
  ViewerModel m;
  evp::telemetry_t tm{};
  tm.header.utime = kT0;
  m.OnTelemetry(tm, kT0);
  tm.header.utime = kT0 + 800000;
  m.OnTelemetry(tm, kT0 + 800000);
  auto s = m.Snapshot(kT0 + 800000);
  EXPECT_EQ(EventsOf(*s, LinkEvent::Kind::kLinkLost).size(), 1u);
  EXPECT_EQ(EventsOf(*s, LinkEvent::Kind::kLinkBack).size(), 1u);
}

TEST(ViewerModel, UnwatchedChannelsHaveNoGapEvents) {
  ViewerModel m;
  evp::slam_map_t map{};
  m.OnSlamMap(map, kT0);
  m.OnSlamMap(map, kT0 + 2000000);  // 1 Hz-ish topic, a 2 s gap is no lost link
  m.Tick(kT0 + 5000000);
  EXPECT_TRUE(EventsOf(*m.Snapshot(kT0 + 5000000), LinkEvent::Kind::kLinkLost).empty());
}

TEST(ViewerModel, AcksAreReportedOnceWithTheirReason) {
  ViewerModel m;
  m.OnCommandSent(7, evp::mission_cmd_t::TYPE_START, kT0);
  m.OnCommandSent(8, evp::mission_cmd_t::TYPE_RESET_SLAM, kT0);
  evp::telemetry_t tm{};
  evp::cmd_ack_t a;
  a.command_id = 7;
  a.accepted = true;
  tm.acks.push_back(a);
  tm.num_acks = 1;
  for (int i = 0; i < 5; ++i) {  // telemetry repeats the recent acks in every message
    tm.header.utime = kT0 + i * 20000;
    m.OnTelemetry(tm, kT0 + i * 20000);
  }
  evp::node_status_t st{};
  st.node = "evp-slam";
  a.command_id = 8;
  a.accepted = false;
  a.reason = "not initialized";
  st.acks.push_back(a);
  st.num_acks = 1;
  m.OnNodeStatus(st, kT0 + 200000);
  m.OnNodeStatus(st, kT0 + 1200000);
  auto s = m.Snapshot(kT0 + 1300000);
  EXPECT_EQ(EventsOf(*s, LinkEvent::Kind::kCommandSent).size(), 2u);
  auto ok = EventsOf(*s, LinkEvent::Kind::kAckAccepted);
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_NE(ok[0].text.find("#7 START"), std::string::npos) << ok[0].text;
  EXPECT_NE(ok[0].text.find("drone"), std::string::npos) << ok[0].text;
  auto refused = EventsOf(*s, LinkEvent::Kind::kAckRefused);
  ASSERT_EQ(refused.size(), 1u);
  EXPECT_NE(refused[0].text.find("#8 RESET_SLAM"), std::string::npos) << refused[0].text;
  EXPECT_NE(refused[0].text.find("evp-slam"), std::string::npos) << refused[0].text;
  EXPECT_NE(refused[0].text.find("not initialized"), std::string::npos) << refused[0].text;
  EXPECT_EQ(s->last_command_id, 8);
}

TEST(ViewerModel, RejectCounterIncreasesAreEvents) {
  ViewerModel m;
  evp::node_status_t st{};
  st.node = "evp-slam";
  evp::counter_t ok{"rx.IMAGE.ok", 100}, bad{"rx.IMAGE.rejected.bad_size", 0};
  st.counters = {ok, bad};
  st.num_counters = 2;
  m.OnNodeStatus(st, kT0);  // 0 rejects: nothing
  st.counters[0].value = 200;
  m.OnNodeStatus(st, kT0 + 1000000);  // ok counter rising is no event
  st.counters[1].value = 3;
  m.OnNodeStatus(st, kT0 + 2000000);
  m.OnNodeStatus(st, kT0 + 3000000);  // unchanged
  st.counters[1].value = 5;
  m.OnNodeStatus(st, kT0 + 4000000);
  auto s = m.Snapshot(kT0 + 4000000);
  auto rej = EventsOf(*s, LinkEvent::Kind::kRejects);
  ASSERT_EQ(rej.size(), 2u);
  EXPECT_NE(rej[0].text.find("+3 (total 3)"), std::string::npos) << rej[0].text;
  EXPECT_NE(rej[1].text.find("+2 (total 5)"), std::string::npos) << rej[1].text;
  EXPECT_NE(rej[1].text.find("evp-slam"), std::string::npos);
}

TEST(ViewerModel, TrackingChangesAndResetsAreEvents) {
  ViewerModel m;
  int64_t t = kT0;
  auto pose = [&](int8_t state, int32_t resets) {
    auto p = PoseAt(t, 0, state);
    p.reset_counter = resets;
    m.OnPose(p, t);
    t += 50000;
  };
  pose(evp::pose_t::STATE_INITIALIZING, 0);
  pose(evp::pose_t::STATE_OK, 0);
  pose(evp::pose_t::STATE_OK, 0);
  pose(evp::pose_t::STATE_LOST, 0);
  pose(evp::pose_t::STATE_RELOCALIZED, 1);
  pose(evp::pose_t::STATE_OK, 1);
  auto s = m.Snapshot(t);
  auto changes = EventsOf(*s, LinkEvent::Kind::kTrackingChange);
  ASSERT_EQ(changes.size(), 4u);
  EXPECT_NE(changes[0].text.find("INITIALIZING -> OK"), std::string::npos) << changes[0].text;
  EXPECT_NE(changes[1].text.find("OK -> LOST"), std::string::npos) << changes[1].text;
  EXPECT_NE(changes[2].text.find("LOST -> RELOCALIZED"), std::string::npos);
  auto resets = EventsOf(*s, LinkEvent::Kind::kReset);
  ASSERT_EQ(resets.size(), 1u);
  EXPECT_NE(resets[0].text.find("0 -> 1"), std::string::npos) << resets[0].text;
  EXPECT_EQ(s->reset_counter, 1);
  EXPECT_EQ(s->tracking_state, evp::pose_t::STATE_OK);
}

TEST(ViewerModel, HistoriesAreBounded) {
  ViewerModelOptions o;
  o.max_trajectory_points = 10;
  o.max_error_samples = 5;
  o.max_link_events = 4;
  ViewerModel m(o);
  for (int i = 0; i < 100; ++i) {
    const int64_t t = kT0 + i * 10000;
    m.OnGroundTruth(TruthAt(t, i), t);
    m.OnPose(PoseAt(t, i + 0.5), t);
  }
  for (int i = 0; i < 20; ++i) m.OnCommandSent(i + 1, evp::mission_cmd_t::TYPE_STOP, kT0);
  auto s = m.Snapshot(kT0 + 1000000);
  ASSERT_EQ(s->estimate.size(), 10u);
  EXPECT_DOUBLE_EQ(s->estimate.back().position_m[0], 99.5);  // newest kept
  EXPECT_DOUBLE_EQ(s->estimate.front().position_m[0], 90.5);
  EXPECT_EQ(s->truth.size(), 10u);
  EXPECT_EQ(s->errors.size(), 5u);
  ASSERT_EQ(s->events.size(), 4u);
  EXPECT_NE(s->events.back().text.find("#20"), std::string::npos);
}

TEST(ViewerModel, RatesPerChannel) {
  ViewerModel m;                  // 2 s window
  for (int i = 0; i < 50; ++i) {  // 5 s at 10 Hz
    const int64_t t = kT0 + i * 100000;
    m.OnPose(PoseAt(t, 0), t);
    if (i % 2 == 0) m.OnGroundTruth(TruthAt(t, 0), t);  // 5 Hz
  }
  const int64_t now = kT0 + 49 * 100000;
  auto s = m.Snapshot(now);
  EXPECT_NEAR(s->channels.at(channels::kPose).rate_hz, 10.0, 0.6);
  EXPECT_NEAR(s->channels.at(channels::kGroundTruth).rate_hz, 5.0, 0.6);
  EXPECT_EQ(s->channels.at(channels::kPose).count, 50);
  // Young channel: 3 messages 0.1 s apart -> 10 Hz, not 3 / 2 s.
  evp::telemetry_t tm{};
  for (int i = 0; i < 3; ++i) m.OnTelemetry(tm, now + i * 100000);
  EXPECT_NEAR(m.Snapshot(now + 200000)->channels.at(channels::kTelemetry).rate_hz, 10.0, 0.1);
  // Silence makes the rate fall.
  EXPECT_NEAR(m.Snapshot(now + 3000000)->channels.at(channels::kPose).rate_hz, 0.0, 1e-9);
}

TEST(ViewerModel, SnapshotsAreImmutableCopies) {
  ViewerModel m;
  m.OnPose(PoseAt(kT0, 1.0), kT0);
  auto before = m.Snapshot(kT0);
  m.OnPose(PoseAt(kT0 + 10000, 2.0), kT0 + 10000);
  EXPECT_EQ(before->estimate.size(), 1u);
  EXPECT_EQ(m.Snapshot(kT0 + 10000)->estimate.size(), 2u);
}

TEST(ViewerModel, SyntheticCircleFlightErrorMatchesTheInjectedOffset) {
  test::CircleFlight flight;
  ViewerModel m;
  for (int i = 0; i < 400; ++i) {  // 20 s: truth at 50 Hz, pose at 25 Hz, same times
    const double t = i * 0.02;
    const int64_t recv = flight.t0_utime + static_cast<int64_t>(t * 1e6);
    m.OnGroundTruth(flight.Truth(t), recv);
    if (i % 2 == 0) m.OnPose(flight.Pose(t), recv + 1000);
  }
  auto s = m.Snapshot(flight.t0_utime + 8000000);
  ASSERT_EQ(s->errors.size(), 200u);
  for (const auto& e : s->errors) {
    double d[3];
    flight.EstimateOffset(1e-6 * static_cast<double>(e.utime - flight.t0_utime), d);
    EXPECT_NEAR(e.error_m, std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), 1e-6);
  }
}

TEST(ViewerModelOptions, CheckAndStrictYaml) {
  ViewerModelOptions o;
  EXPECT_NO_THROW(o.Check());
  o.link_gap_s = 0;
  EXPECT_THROW(o.Check(), ConfigError);
  ViewerModelOptions r;
  EXPECT_THROW(ReadOptions(ParseYaml("link_gap: 1.0", "test"), "", &r), ConfigError);
  ReadOptions(ParseYaml("link_gap_s: 0.8", "test"), "", &r);
  EXPECT_DOUBLE_EQ(r.link_gap_s, 0.8);
}

}  // namespace
}  // namespace evp::gui
