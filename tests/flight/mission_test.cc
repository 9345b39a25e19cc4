// Mission state machine tests: command refusals with reasons (and that they leave the flight
// untouched), pause/resume, land, return, retransmitted commands, waypoints, YAML missions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "evp/common/options.h"
#include "evp/flight/flight_sim.h"
#include "flight_test_util.h"

namespace evp::flight {
namespace {

using ftest::CalmTruthOptions;
using ftest::Cmd;
using ftest::Configure;
using ftest::RunFor;
using ftest::RunUntil;

MissionSpec Lawnmower() {
  MissionSpec m;
  m.pattern = "lawnmower";
  m.altitude_m = 5;
  m.field_length_m = 20;
  m.field_width_m = 10;
  m.row_spacing_m = 5;
  m.speed_m_s = 2;
  return m;
}

/// Expects the command refused with a reason containing `why`.
void ExpectRefused(FlightSim* sim, const MissionCommand& c, const std::string& why) {
  const std::optional<CommandAck> ack = sim->HandleCommand(c);
  ASSERT_TRUE(ack.has_value());
  EXPECT_FALSE(ack->accepted) << "command type " << c.type;
  EXPECT_EQ(ack->id, c.id);
  EXPECT_NE(ack->reason.find(why), std::string::npos) << "reason: '" << ack->reason << "'";
}

TEST(Mission, RefusalsOnTheGround) {
  FlightSim sim(CalmTruthOptions(31));
  RunFor(&sim, 0.5);
  ExpectRefused(&sim, Cmd(1, kCmdStart), "start while not configured");
  ExpectRefused(&sim, Cmd(2, kCmdResume), "resume without a paused mission");
  ExpectRefused(&sim, Cmd(3, kCmdStop), "stop while not flying");
  ExpectRefused(&sim, Cmd(4, kCmdLand), "land while not airborne");
  ExpectRefused(&sim, Cmd(5, kCmdReturn), "return while not airborne");
  ExpectRefused(&sim, Cmd(6, 42), "unknown command type 42");
  ExpectRefused(&sim, Cmd(0, kCmdStart), "command_id must be > 0");
  MissionSpec m = Lawnmower();
  m.altitude_m = 500;
  ExpectRefused(&sim, Configure(7, m), "altitude_m 500 m out of range");
  m = Lawnmower();
  m.pattern = "spiral";
  ExpectRefused(&sim, Configure(8, m), "unknown mission pattern 'spiral'");
  m = Lawnmower();
  m.speed_m_s = std::nan("");
  ExpectRefused(&sim, Configure(9, m), "finite");
  m.pattern = "waypoints";
  m.speed_m_s = 2;
  m.waypoints.resize(2);
  m.waypoints[0].position_m = {1, 2, 3};
  m.waypoints[1].position_m = {1, std::nan(""), 3};
  ExpectRefused(&sim, Configure(10, m), "waypoint 1: position is not finite");
  m.waypoints.clear();
  ExpectRefused(&sim, Configure(11, m), "without waypoints");
  EXPECT_EQ(sim.state(), MissionState::kIdle);
  // Not for the flight: no acknowledgement at all.
  EXPECT_FALSE(sim.HandleCommand(Cmd(12, kCmdResetSlam)).has_value());
  EXPECT_FALSE(sim.HandleCommand(Cmd(14, kCmdSaveMap)).has_value());
  EXPECT_FALSE(sim.HandleCommand(Cmd(15, kCmdLoadMap)).has_value());
  EXPECT_FALSE(sim.HandleCommand(Cmd(13, kCmdConfigure)).has_value());
}

TEST(Mission, StartWithoutAnyPositionSourceIsRefused) {
  FlightOptions o = CalmTruthOptions(32);
  o.sensors.gps.denied = true;
  FlightSim sim(o);
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  ExpectRefused(&sim, Cmd(2, kCmdStart), "no position source");
  EXPECT_EQ(sim.state(), MissionState::kConfigured);
}

/// Flies the lawnmower for 25 s; with `bad` commands interleaved every few seconds.
FlightSim FlyLawnmower(bool bad) {
  FlightOptions o;  // estimated feedback, GPS, gusts: the whole simulation in play
  o.seed = 33;
  o.wind.gust_sigma_m_s = 0.5;
  FlightSim sim(o);
  RunFor(&sim, 0.5);
  EXPECT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  EXPECT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  int64_t id = 100;
  for (int k = 0; k < 5; ++k) {
    RunFor(&sim, 5);
    if (!bad) continue;
    ExpectRefused(&sim, Cmd(++id, kCmdResume), "resume without a paused mission");
    ExpectRefused(&sim, Cmd(++id, kCmdStart), "start while airborne");
    ExpectRefused(&sim, Cmd(++id, 77), "unknown command type");
    MissionSpec m = Lawnmower();
    m.waypoints.push_back({});
    m.pattern = "waypoints";
    m.waypoints[0].position_m = {std::nan(""), 0, 5};
    ExpectRefused(&sim, Configure(++id, m), "configure while airborne");
    MissionCommand link = Cmd(++id, kCmdConfigure);
    link.has_link = true;
    link.link.pose_timeout_s = -1;
    ExpectRefused(&sim, link, "configure while airborne");
  }
  return sim;
}

TEST(Mission, BadCommandsDoNotDisturbTheFlight) {
  FlightSim clean = FlyLawnmower(false);
  FlightSim disturbed = FlyLawnmower(true);
  EXPECT_EQ(disturbed.state(), MissionState::kFlying);
  EXPECT_EQ(clean.state(), disturbed.state());
  // Deterministic simulation: refused commands leave no trace at all.
  EXPECT_EQ(clean.truth().position_m, disturbed.truth().position_m);
  EXPECT_EQ(clean.truth().velocity_m_s, disturbed.truth().velocity_m_s);
  EXPECT_GT(clean.truth().position_m.z(), 4.0);
}

TEST(Mission, PauseHoversAndResumeCompletes) {
  FlightSim sim(CalmTruthOptions(34));
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  RunFor(&sim, 12);
  ASSERT_EQ(sim.state(), MissionState::kFlying);
  ASSERT_GT(sim.truth().velocity_m_s.norm(), 1.0);
  ASSERT_TRUE(sim.HandleCommand(Cmd(3, kCmdStop))->accepted);
  EXPECT_EQ(sim.state(), MissionState::kPaused);
  RunFor(&sim, 4);
  const Eigen::Vector3d held = sim.truth().position_m;
  RunFor(&sim, 5);
  EXPECT_LT(sim.truth().velocity_m_s.norm(), 0.05);
  EXPECT_LT((sim.truth().position_m - held).norm(), 0.05);
  ExpectRefused(&sim, Cmd(4, kCmdStart), "start while airborne");
  ASSERT_TRUE(sim.HandleCommand(Cmd(5, kCmdResume))->accepted);
  EXPECT_EQ(sim.state(), MissionState::kFlying);
  RunUntil(&sim, 200, [&] { return sim.state() == MissionState::kLanded; });
  EXPECT_EQ(sim.state(), MissionState::kLanded);
  EXPECT_LT(sim.truth().position_m.head<2>().norm(), 0.3);
  // Landed: the mission can be flown again.
  EXPECT_TRUE(sim.HandleCommand(Cmd(6, kCmdStart))->accepted);
}

TEST(Mission, LandWhereItIs) {
  FlightSim sim(CalmTruthOptions(35));
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  RunFor(&sim, 12);
  ASSERT_TRUE(sim.HandleCommand(Cmd(3, kCmdLand))->accepted);
  EXPECT_EQ(sim.state(), MissionState::kLanding);
  const Eigen::Vector3d at = sim.truth().position_m;
  ExpectRefused(&sim, Cmd(4, kCmdReturn), "return while landing");
  const double t = RunUntil(&sim, 60, [&] { return sim.state() == MissionState::kLanded; });
  EXPECT_EQ(sim.state(), MissionState::kLanded);
  EXPECT_LT(t, 20);
  EXPECT_LT((sim.truth().position_m.head<2>() - at.head<2>()).norm(), 2.5);  // braking distance
  EXPECT_TRUE(sim.truth().on_ground);
  EXPECT_FALSE(sim.armed());
}

TEST(Mission, ReturnFliesHomeAndLands) {
  FlightSim sim(CalmTruthOptions(36));
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  RunFor(&sim, 20);
  ASSERT_GT(sim.truth().position_m.head<2>().norm(), 5.0);
  ASSERT_TRUE(sim.HandleCommand(Cmd(3, kCmdReturn))->accepted);
  EXPECT_EQ(sim.state(), MissionState::kReturning);
  RunUntil(&sim, 90, [&] { return sim.state() == MissionState::kLanded; });
  EXPECT_EQ(sim.state(), MissionState::kLanded);
  EXPECT_LT(sim.truth().position_m.head<2>().norm(), 0.2);
}

TEST(Mission, RetransmittedCommandIsAnsweredNotRepeated) {
  FlightSim sim(CalmTruthOptions(37));
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, Lawnmower()))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  RunFor(&sim, 10);
  ASSERT_TRUE(sim.HandleCommand(Cmd(3, kCmdStop))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(4, kCmdResume))->accepted);
  // Command 3 again (the ack was lost): accepted again, but the mission is not paused.
  const std::optional<CommandAck> again = sim.HandleCommand(Cmd(3, kCmdStop));
  ASSERT_TRUE(again.has_value());
  EXPECT_TRUE(again->accepted);
  EXPECT_EQ(sim.state(), MissionState::kFlying);
}

TEST(Mission, WaypointsAreVisitedAndHeld) {
  FlightSim sim(CalmTruthOptions(38));
  MissionSpec m;
  m.pattern = "waypoints";
  m.altitude_m = 4;
  m.speed_m_s = 2;
  m.waypoints.resize(3);
  m.waypoints[0].position_m = {5, 0, 4};
  m.waypoints[0].hold_s = 3;
  m.waypoints[1].position_m = {5, 5, 6};
  m.waypoints[1].speed_m_s = 1;
  m.waypoints[2].position_m = {0, 5, 4};
  RunFor(&sim, 0.5);
  ASSERT_TRUE(sim.HandleCommand(Configure(1, m))->accepted);
  ASSERT_TRUE(sim.HandleCommand(Cmd(2, kCmdStart))->accepted);
  double closest[3] = {1e9, 1e9, 1e9};
  double held_near_first_s = 0;
  RunUntil(&sim, 120, [&] { return sim.state() == MissionState::kLanded; }, [&] {
    for (int i = 0; i < 3; ++i) {
      const auto& w = m.waypoints[i].position_m;
      const double d = (sim.truth().position_m - Eigen::Vector3d(w[0], w[1], w[2])).norm();
      closest[i] = std::min(closest[i], d);
      if (i == 0 && d < 0.05) held_near_first_s += sim.dt_s();
    }
  });
  for (double c : closest) EXPECT_LT(c, 0.05);
  EXPECT_GT(held_near_first_s, 3.0);
  EXPECT_EQ(sim.state(), MissionState::kLanded);
}

TEST(Mission, YamlMissionFileIsReadStrictly) {
  MissionSpec m;
  ReadOptions(ParseYaml("pattern: waypoints\naltitude_m: 5\nwaypoints:\n"
                        "  - {position_m: [1, 2, 5], hold_s: 2}\n"
                        "  - {position_m: [3, 4, 6], speed_m_s: 1.5}\n",
                        "mission.yaml"),
              "", &m);
  ASSERT_EQ(m.waypoints.size(), 2u);
  EXPECT_DOUBLE_EQ(m.waypoints[1].position_m[2], 6.0);
  EXPECT_DOUBLE_EQ(m.waypoints[1].speed_m_s, 1.5);
  MissionSpec bad;
  EXPECT_THROW(ReadOptions(ParseYaml("pattern: circle\nradius: 3\n", "m.yaml"), "", &bad), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("pattern: circle\ncircle_radius_m: -3\n", "m.yaml"), "", &bad),
               ConfigError);
  // Every mission file under config/flight/ is valid.
  for (const char* f : {"lawnmower.yaml", "circle.yaml", "waypoints.yaml"}) {
    const char* src = std::getenv("EVP_SOURCE_DIR");
    ASSERT_NE(src, nullptr);
    EXPECT_NO_THROW(LoadOptionsFile<MissionSpec>(std::string(src) + "/config/flight/" + f)) << f;
  }
}

TEST(Mission, LinkSettingsAreCheckedAndApplied) {
  FlightSim sim(CalmTruthOptions(39));
  MissionCommand c = Cmd(1, kCmdConfigure);
  c.has_link = true;
  c.link.pose_timeout_s = 0.3;
  c.link.telemetry_rate_hz = 20;
  ExpectRefused(&sim, c, "telemetry_rate_hz");
  c.id = 2;
  c.link.telemetry_rate_hz = 100;
  ASSERT_TRUE(sim.HandleCommand(c)->accepted);
  EXPECT_DOUBLE_EQ(sim.link().telemetry_rate_hz, 100);
  EXPECT_DOUBLE_EQ(sim.link().pose_timeout_s, 0.3);
  EXPECT_EQ(sim.state(), MissionState::kIdle);  // no mission in it
}

}  // namespace
}  // namespace evp::flight
