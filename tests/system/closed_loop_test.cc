// The whole simulated system in its own network namespace, real programs over real UDP
// multicast: evp-flight (6-DoF simulator, controller, mission state machine), evp-camera (the
// ground_truth source: renders what the true camera pose sees), evp-slam and evp-record, with
// the mission started over MISSION_CMD by evp-fly-mission. Every program is run with the
// configuration the simulated flight uses (config/sim), only the mission is the short one of
// config/test. The recording is then decoded and scored against the simulator's ground truth.
#include <gtest/gtest.h>
#include <signal.h>

#include <iostream>
#include <memory>
#include <string>

#include "support/netns.h"
#include "system_test_util.h"

namespace evp::system_test {
namespace {

using T = evp::telemetry_t;

// Bounds of the pose error (evp-eval ate, SE(3) alignment, the map the drone flew home on),
// from measured runs on a loaded 2-core machine (tests/system/README.md: ATE RMSE 0.09-0.22 m,
// max 0.29-0.88 m over ~59 m of path), with a margin of 2.3x (RMSE) and 2.3x (max) for CI.
constexpr double kMaxAteRmse_m = 0.5;
constexpr double kMaxPoseError_m = 2.0;
// The drone flies home on the estimate and lands there: the true touchdown point must be close
// to the take-off point (drift of the estimate plus controller error; measured 0.62-1.06 m).
constexpr double kMaxLandingOffset_m = 2.0;

/// The four long-running programs of the simulated flight, started in the order a deployment
/// starts them (recorder first), each with its config/sim configuration.
class SimSystem {
 public:
  explicit SimSystem(const RunDir& run) : run_(run) {}

  /// Starts them; false (with a test failure) if one did not come up.
  bool Start() {
    const std::string bin = procman::test::BinDir();
    record_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{bin + "/evp-record", "--config", "config/sim/record.yaml",
                                 "--dir", run_.File("logs")},
        run_.File("record.out"));
    if (!record_->WaitForOutput("started", 10000)) {
      ADD_FAILURE() << "evp-record did not start:\n" << record_->Output();
      return false;
    }
    slam_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{bin + "/evp-slam", "--config", "config/sim/slam.yaml"},
        run_.File("slam.out"));
    if (!slam_->WaitForOutput("listening on", 20000)) {
      ADD_FAILURE() << "evp-slam did not start:\n" << slam_->Output();
      return false;
    }
    camera_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{bin + "/evp-camera", "--config", "config/sim/camera.yaml"},
        run_.File("camera.out"));
    flight_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{bin + "/evp-flight", "--config", "config/sim/flight.yaml"},
        run_.File("flight.out"));
    std::string out;
    if (Mission("wait idle --timeout 30", &out) != 0) {
      ADD_FAILURE() << "no TELEMETRY from evp-flight:\n" << out << flight_->Output();
      return false;
    }
    return true;
  }

  /// Stops every program still running with SIGINT, as procman does, and expects each to exit
  /// cleanly (status 0) within 7 s.
  void StopAll() {
    for (auto* p : {&camera_, &flight_, &slam_, &record_}) {
      if (!*p) continue;
      (*p)->Signal(SIGINT);
      EXPECT_EQ((*p)->ExitCode(7000), 0) << (*p)->Output();
      p->reset();
    }
  }

  ChildProcess& slam() { return *slam_; }
  ChildProcess& flight() { return *flight_; }

 private:
  const RunDir& run_;
  std::unique_ptr<ChildProcess> record_, slam_, camera_, flight_;
};

/// The mission command of the procman configs, flying the short mission.
std::unique_ptr<ChildProcess> StartMission(const RunDir& run) {
  return std::make_unique<ChildProcess>(
      std::vector<std::string>{procman::test::BinDir() + "/evp-fly-mission", "--config",
                               kShortMission},
      run.File("mission.out"));
}

TEST(ClosedLoop, ShortLawnmowerFlownOnTheVisualEstimateAndLanded) {
  EVP_REQUIRE_NETNS();
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0", 1);
  RunDir run;
  ASSERT_TRUE(run.ok());
  SimSystem sys(run);
  ASSERT_TRUE(sys.Start());
  auto mission = StartMission(run);
  const int mission_rc = mission->ExitCode(300000);
  sys.StopAll();
  ASSERT_EQ(mission_rc, 0) << mission->Output();
  EXPECT_NE(mission->Output().find("enable-estimation"), std::string::npos);

  const std::string log = FindLog(run.File("logs"));
  ASSERT_FALSE(log.empty()) << "no recording";
  const FlightRecord rec = ReadFlightLog(log);
  EXPECT_EQ(rec.undecodable, 0);
  EXPECT_EQ(rec.damaged_regions, 0);
  const auto states = rec.States();
  // Take-off, the lawnmower, home, landing; never a failsafe.
  EXPECT_EQ(StateNames(states).find("FAILSAFE"), std::string::npos) << StateNames(states);
  EXPECT_NE(StateNames(states).find("TAKING_OFF FLYING RETURNING LANDING LANDED"), std::string::npos)
      << StateNames(states);
  // Flown on the estimate: once the controller switched to VISION it stayed there to the
  // touchdown.
  const TelemetrySample* landed = rec.First(T::MISSION_LANDED);
  ASSERT_NE(landed, nullptr);
  EXPECT_EQ(landed->source, T::SOURCE_VISION);
  int64_t vision_from = -1;
  for (const auto& t : rec.telemetry) {
    if (t.source == T::SOURCE_VISION && vision_from < 0) vision_from = t.utime;
    if (vision_from >= 0 && t.utime <= landed->utime) {
      EXPECT_EQ(t.source, T::SOURCE_VISION) << "left VISION at t=" << (t.utime - vision_from) * 1e-6 << " s";
      if (t.source != T::SOURCE_VISION) break;
    }
  }
  ASSERT_GE(vision_from, 0) << "never flew on VISION";
  const double flying_s = rec.SecondsIn(T::MISSION_FLYING);
  const double flying_vision_s = rec.SecondsIn(T::MISSION_FLYING, T::SOURCE_VISION);
  EXPECT_GT(flying_vision_s, 0.5 * flying_s) << "the lawnmower was flown mostly on GPS";
  EXPECT_GT(rec.SecondsIn(T::MISSION_RETURNING, T::SOURCE_VISION) +
                rec.SecondsIn(T::MISSION_LANDING, T::SOURCE_VISION), 5.0);
  // Landed where it took off.
  const Eigen::Vector3d touchdown = rec.TruthAt(landed->utime);
  const Eigen::Vector3d home = rec.truth.empty() ? Eigen::Vector3d::Constant(NAN) : rec.truth.front().position_m;
  EXPECT_LT((touchdown - home).head<2>().norm(), kMaxLandingOffset_m)
      << "touchdown " << touchdown.transpose() << ", take-off " << home.transpose();
  EXPECT_LT(touchdown.z(), 0.3);

  // The pose error, from the recording, as a user scores it.
  AteFigures ate;
  ASSERT_TRUE(EvalAte(log, &ate)) << ate.output;
  EXPECT_GE(ate.pairs, 500) << ate.output;
  EXPECT_LT(ate.rmse_m, kMaxAteRmse_m) << ate.output;
  EXPECT_LT(ate.max_m, kMaxPoseError_m) << ate.output;
  // And into the database, as scripts/sim-mission does.
  std::string out;
  const std::string db = run.File("flight.sqlite");
  EXPECT_EQ(RunCommand(procman::test::BinDir() + "/evp-log2db " + log + " " + db, &out), 0) << out;
  EXPECT_TRUE(std::filesystem::exists(db));

  int tracking = 0;
  for (const auto& p : rec.poses) tracking += p.tracking_state == evp::pose_t::STATE_OK;
  std::cout << "closed loop: " << rec.images << " images, " << rec.poses.size() << " poses ("
            << tracking << " tracking), flying " << flying_s << " s (" << flying_vision_s
            << " s on VISION), touchdown " << (touchdown - home).head<2>().norm()
            << " m from take-off; ATE RMSE " << ate.rmse_m << " m, max " << ate.max_m
            << " m over " << ate.gt_length_m << " m (" << ate.pairs << " pairs)\n"
            << "states: " << StateNames(states) << "\n";
}

TEST(ClosedLoop, SlamStoppedMidFlightTheDroneHoversThenLands) {
  EVP_REQUIRE_NETNS();
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0", 1);
  RunDir run;
  ASSERT_TRUE(run.ok());
  SimSystem sys(run);
  ASSERT_TRUE(sys.Start());
  auto mission = StartMission(run);
  std::string out;
  ASSERT_EQ(Mission("wait flying --source vision --timeout 150", &out), 0)
      << out << mission->Output();
  // The base station's SLAM goes away mid-flight (stopped as procman stops it).
  sys.slam().Signal(SIGINT);
  EXPECT_EQ(sys.slam().ExitCode(7000), 0) << sys.slam().Output();
  EXPECT_EQ(Mission("wait failsafe --source none --timeout 15", &out), 0) << out;
  EXPECT_EQ(Mission("wait landed --timeout 120", &out), 0) << out;
  EXPECT_EQ(mission->ExitCode(30000), 0) << mission->Output();
  sys.StopAll();

  const std::string log = FindLog(run.File("logs"));
  ASSERT_FALSE(log.empty());
  const FlightRecord rec = ReadFlightLog(log);
  const auto states = rec.States();
  EXPECT_NE(StateNames(states).find("FLYING FAILSAFE LANDING LANDED"), std::string::npos)
      << StateNames(states);
  const TelemetrySample* failsafe = rec.First(T::MISSION_FAILSAFE);
  ASSERT_NE(failsafe, nullptr);
  const TelemetrySample* landing = rec.First(T::MISSION_LANDING, failsafe->utime);
  const TelemetrySample* landed = rec.First(T::MISSION_LANDED, failsafe->utime);
  ASSERT_NE(landing, nullptr);
  ASSERT_NE(landed, nullptr);
  ASSERT_FALSE(rec.poses.empty());
  // Detected once no pose came for the mission's estimate_timeout_s (1 s), not much later.
  const double silent_s = (failsafe->utime - rec.poses.back().utime) * 1e-6;
  EXPECT_GE(silent_s, 0.9);
  EXPECT_LT(silent_s, 4.0);
  // Hovered (failsafe.hover_s = 4 s) without a position source, holding its height, then landed.
  const double hover_s = (landing->utime - failsafe->utime) * 1e-6;
  EXPECT_GT(hover_s, 3.5);
  EXPECT_LT(hover_s, 6.0);
  for (const auto& t : rec.telemetry) {
    if (t.utime >= failsafe->utime) {
      EXPECT_NE(t.source, T::SOURCE_VISION);
    }
  }
  const Eigen::Vector3d at_failsafe = rec.TruthAt(failsafe->utime);
  double max_height_change = 0, max_drift = 0;
  for (const auto& s : rec.truth) {
    if (s.utime < failsafe->utime || s.utime > landing->utime) continue;
    max_height_change = std::max(max_height_change, std::abs(s.position_m.z() - at_failsafe.z()));
    max_drift = std::max(max_drift, (s.position_m - at_failsafe).head<2>().norm());
  }
  EXPECT_GT(at_failsafe.z(), 5.0);
  EXPECT_LT(max_height_change, 1.0);
  EXPECT_LT(max_drift, 4.0);
  EXPECT_LT(rec.TruthAt(landed->utime).z(), 0.3);
  std::cout << "failsafe: " << silent_s << " s without a pose -> FAILSAFE at "
            << at_failsafe.z() << " m, hovered " << hover_s << " s (height within "
            << max_height_change << " m, drift " << max_drift << " m), landed "
            << (landed->utime - landing->utime) * 1e-6 << " s later\nstates: "
            << StateNames(states) << "\n";
}

}  // namespace
}  // namespace evp::system_test
