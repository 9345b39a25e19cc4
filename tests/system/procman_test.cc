// The simulated system started by procman with the project's own configs and the real
// programs: procman/evp.pmd across two "hosts" (network namespaces joined by a veth pair, a
// deputy in each, the sheriff on the base), procman/evp-local.pmd on one host with the
// sheriff's own deputy (-l), and evp-slam killed mid-flight under procman (auto_respawn).
// The configs are used unchanged; only the mission is the short one of config/test, through
// evp-fly-mission's EVP_MISSION (inherited from the deputy's environment).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "evp/common/time.h"
#include "support/netns.h"
#include "system_test_util.h"

namespace evp::system_test {
namespace {

using T = evp::telemetry_t;

const char* kPrograms[] = {"evp-camera", "evp-flight", "evp-slam", "evp-record", "evp-fly-mission",
                           "evp-mission", "lcm-logger"};

ino_t NetnsOf(pid_t pid) {
  struct stat st {};
  if (stat(("/proc/" + std::to_string(pid) + "/ns/net").c_str(), &st) != 0) return 0;
  return st.st_ino;
}

/// Live processes of the program `name` in the network namespaces `netns` (inodes), as the
/// deputies start it (argv[0] is the bare name; evp-fly-mission is a bash script; lcm-logger is
/// evp-record's child). Other people's runs on the same machine are in other namespaces.
std::vector<pid_t> Running(const std::string& name, const std::vector<ino_t>& netns) {
  std::vector<pid_t> all = FindProcesses(name + " ");
  for (const char* shell : {"bash ", "/bin/bash ", "/usr/bin/bash ", "/usr/bin/env bash "}) {
    for (pid_t p : FindProcesses(shell + procman::test::BinDir() + "/" + name)) all.push_back(p);
  }
  std::vector<pid_t> pids;
  for (pid_t p : all) {
    if (std::find(netns.begin(), netns.end(), NetnsOf(p)) != netns.end()) pids.push_back(p);
  }
  return pids;
}

/// How many EVP processes run in `netns`; `which` names them.
int RunningEvpProcesses(const std::vector<ino_t>& netns, std::string* which) {
  int n = 0;
  which->clear();
  for (const char* name : kPrograms) {
    const auto pids = Running(name, netns);
    n += static_cast<int>(pids.size());
    if (!pids.empty()) *which += std::string(name) + " ";
  }
  return n;
}

ino_t NetnsNamed(const std::string& name) {
  struct stat st {};
  if (stat(("/run/netns/" + name).c_str(), &st) != 0) return 0;
  return st.st_ino;
}

std::vector<pid_t> NetnsPids(const std::string& name) {
  std::string out;
  std::vector<pid_t> pids;
  RunCommand("ip netns pids " + name, &out);
  std::size_t pos = 0;
  while (pos < out.size()) {
    const std::size_t end = out.find('\n', pos);
    const std::string line = out.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    if (!line.empty()) pids.push_back(std::stoi(line));
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  std::sort(pids.begin(), pids.end());
  return pids;
}

/// The recording of a completed short mission: flown on the estimate, landed, no failsafe.
void ExpectCompletedOnVision(const std::string& log) {
  const FlightRecord rec = ReadFlightLog(log);
  const std::string states = StateNames(rec.States());
  EXPECT_NE(states.find("TAKING_OFF FLYING RETURNING LANDING LANDED"), std::string::npos) << states;
  EXPECT_EQ(states.find("FAILSAFE"), std::string::npos) << states;
  const TelemetrySample* landed = rec.First(T::MISSION_LANDED);
  ASSERT_NE(landed, nullptr);
  EXPECT_EQ(landed->source, T::SOURCE_VISION);
  EXPECT_GT(rec.SecondsIn(T::MISSION_FLYING, T::SOURCE_VISION), 5.0);
  AteFigures ate;
  EXPECT_TRUE(EvalAte(log, &ate)) << ate.output;
  EXPECT_LT(ate.rmse_m, 0.5) << ate.output;  // the bound of closed_loop_test.cc
  std::cout << log << ": " << rec.images << " images, " << rec.poses.size() << " poses, "
            << rec.SecondsIn(T::MISSION_FLYING, T::SOURCE_VISION) << " s flying on VISION, ATE RMSE "
            << ate.rmse_m << " m, max " << ate.max_m << " m\nstates: " << states << "\n";
}

TEST(ProcmanSystem, TwoHostsSimMissionFromEvpPmdThenStopAllLeavesNoProcess) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  std::string left;
  evp::test::ScopedNetns drone_ns("evp-sys-drone");
  evp::test::ScopedNetns base_ns("evp-sys-base");
  ASSERT_TRUE(drone_ns.ok() && base_ns.ok());
  ASSERT_TRUE(evp::test::ConnectVeth(drone_ns, base_ns));
  const std::vector<ino_t> both = {NetnsNamed(drone_ns.name()), NetnsNamed(base_ns.name())};
  RunDir run;  // both deputies' working directory (one machine's disk stands in for two)
  ASSERT_TRUE(run.ok());
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=1", 1);  // LAN-wide, as evp.pmd says
  setenv("EVP_MISSION", kShortMission, 1);
  const std::string bin = procman::test::BinDir();
  const std::string config = SourceDir() + "/procman/evp.pmd";
  ChildProcess drone({"ip", "netns", "exec", drone_ns.name(), bin + "/evp-deputy", "-i", "drone"},
                     run.File("deputy-drone.out"));
  ChildProcess base({"ip", "netns", "exec", base_ns.name(), bin + "/evp-deputy", "-i", "base"},
                    run.File("deputy-base.out"));
  ASSERT_TRUE(drone.WaitForOutput("ready", 5000)) << drone.Output();
  ASSERT_TRUE(base.WaitForOutput("ready", 5000)) << base.Output();
  ChildProcess sheriff({"ip", "netns", "exec", base_ns.name(), bin + "/evp-sheriff", "-n", config,
                        "sim-mission"}, run.File("sheriff.out"));
  ASSERT_EQ(sheriff.ExitCode(400000), 0) << sheriff.Output();
  const std::string out = sheriff.Output();
  EXPECT_NE(out.find("[base] mission: Stopped (OK)"), std::string::npos) << out;
  EXPECT_NE(out.find("script \"sim-mission\" finished"), std::string::npos) << out;
  // The commands outlive the sheriff, each on its host.
  for (const char* name : {"evp-camera", "evp-flight"}) {
    const auto pids = Running(name, both);
    ASSERT_EQ(pids.size(), 1u) << name;
    EXPECT_EQ(NetnsOf(pids[0]), NetnsNamed(drone_ns.name())) << name;
  }
  for (const char* name : {"evp-slam", "evp-record"}) {
    const auto pids = Running(name, both);
    ASSERT_EQ(pids.size(), 1u) << name;
    EXPECT_EQ(NetnsOf(pids[0]), NetnsNamed(base_ns.name())) << name;
  }
  ChildProcess stop({"ip", "netns", "exec", base_ns.name(), bin + "/evp-sheriff", "-n", config,
                     "stop-all"}, run.File("stop.out"));
  ASSERT_EQ(stop.ExitCode(60000), 0) << stop.Output();
  EXPECT_EQ(stop.Output().find("Stopped (Error)"), std::string::npos) << stop.Output();
  EXPECT_NE(stop.Output().find("[base] slam: Stopped (OK)"), std::string::npos) << stop.Output();
  EXPECT_NE(stop.Output().find("[drone] flight: Stopped (OK)"), std::string::npos) << stop.Output();
  EXPECT_EQ(RunningEvpProcesses(both, &left), 0) << "left behind: " << left;
  // Only the deputies are left in the namespaces.
  EXPECT_EQ(NetnsPids(drone_ns.name()), std::vector<pid_t>{drone.pid()});
  EXPECT_EQ(NetnsPids(base_ns.name()), std::vector<pid_t>{base.pid()});
  drone.Signal(SIGTERM);
  base.Signal(SIGTERM);
  EXPECT_EQ(drone.ExitCode(5000), 0);
  EXPECT_EQ(base.ExitCode(5000), 0);
  const std::string log = FindLog(run.File("logs"));  // evp.pmd's recorder: logs/ of the base
  ASSERT_FALSE(log.empty()) << "no recording";
  ExpectCompletedOnVision(log);
}

/// Starts what scripts/sim-mission runs, inside `ns`: a lone-ranger sheriff (-l, its own deputy)
/// on procman/evp-local.pmd running the sim-mission script with the short mission, output to
/// the run's sheriff.out.
std::unique_ptr<ChildProcess> StartLoneRangerSimMission(const evp::test::ScopedNetns& ns,
                                                        const RunDir& run) {
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0", 1);
  setenv("EVP_MISSION", kShortMission, 1);
  return std::make_unique<ChildProcess>(
      std::vector<std::string>{"ip", "netns", "exec", ns.name(),
                               procman::test::BinDir() + "/evp-sheriff", "-l", "-n",
                               "--on-script-complete", "exit",
                               SourceDir() + "/procman/evp-local.pmd", "sim-mission"},
      run.File("sheriff.out"));
}

TEST(ProcmanSystem, OneHostLoneRangerSimMissionFromEvpLocalPmd) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  std::string left;
  evp::test::ScopedNetns ns("evp-sys-local");
  ASSERT_TRUE(ns.ok());
  const std::vector<ino_t> here = {NetnsNamed(ns.name())};
  RunDir run;
  ASSERT_TRUE(run.ok());
  const std::unique_ptr<ChildProcess> sheriff_process = StartLoneRangerSimMission(ns, run);
  ChildProcess& sheriff = *sheriff_process;
  ASSERT_EQ(sheriff.ExitCode(400000), 0) << sheriff.Output();
  EXPECT_NE(sheriff.Output().find("[localhost] mission: Stopped (OK)"), std::string::npos)
      << sheriff.Output();
  // The sheriff's own deputy stopped every command on the way out.
  EXPECT_TRUE(Eventually([&] { return RunningEvpProcesses(here, &left) == 0; }, 8000)) << left;
  EXPECT_TRUE(NetnsPids(ns.name()).empty());
  const std::string log = FindLog(run.File("logs"));
  ASSERT_FALSE(log.empty()) << "no recording";
  ExpectCompletedOnVision(log);
}

TEST(ProcmanSystem, SlamKilledMidFlightIsRespawnedAndTheFlightRecovers) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  std::string left;
  evp::test::ScopedNetns ns("evp-sys-respawn");
  ASSERT_TRUE(ns.ok());
  const std::vector<ino_t> here = {NetnsNamed(ns.name())};
  RunDir run;
  ASSERT_TRUE(run.ok());
  const std::unique_ptr<ChildProcess> sheriff_process = StartLoneRangerSimMission(ns, run);
  ChildProcess& sheriff = *sheriff_process;
  std::string out;
  ASSERT_EQ(Mission("wait flying --source vision --timeout 200", &out, ns.Exec()), 0)
      << out << sheriff.Output();
  const auto slam = Running("evp-slam", here);
  ASSERT_EQ(slam.size(), 1u);
  // SLAM crashes.
  const int64_t killed_us = evp::WallTimeUs();
  kill(slam[0], SIGKILL);
  // The deputy respawns it (evp-local.pmd: auto_respawn).
  EXPECT_TRUE(Eventually([&] {
    const auto now = Running("evp-slam", here);
    return now.size() == 1 && now[0] != slam[0];
  }, 5000)) << sheriff.Output();
  // The drone either bridges the gap or its failsafe does (asserted below from the recording).
  EXPECT_EQ(Mission("wait landed --timeout 150", &out, ns.Exec()), 0) << out;
  // The mission command ends with the landing, and with it the script and the sheriff.
  ASSERT_EQ(sheriff.ExitCode(60000), 0) << sheriff.Output();
  EXPECT_NE(sheriff.Output().find("[localhost] mission: Stopped (OK)"), std::string::npos);
  EXPECT_TRUE(Eventually([&] { return RunningEvpProcesses(here, &left) == 0; }, 8000)) << left;

  const std::string log = FindLog(run.File("logs"));
  ASSERT_FALSE(log.empty());
  const FlightRecord rec = ReadFlightLog(log);
  const std::string states = StateNames(rec.States());
  const TelemetrySample* landed = rec.First(T::MISSION_LANDED);
  ASSERT_NE(landed, nullptr) << states;
  // The respawned SLAM receives the images again and builds a new map; its reset counter
  // continues above the old process's (evp-slam reset_counter_base), so the drone knows the
  // visual frame changed.
  auto usable = [](const PoseSample& p) {
    return p.metric && (p.tracking_state == evp::pose_t::STATE_OK ||
                        p.tracking_state == evp::pose_t::STATE_RELOCALIZED);
  };
  int after = 0, after_usable = 0, max_reset_before = -1, min_reset_after = 1 << 30;
  int64_t last_old_us = -1, first_new_us = -1;
  for (const auto& p : rec.poses) {
    if (p.log_utime < killed_us) {
      max_reset_before = std::max(max_reset_before, p.reset_counter);
      if (usable(p)) last_old_us = std::max(last_old_us, p.utime);
      continue;
    }
    ++after;
    min_reset_after = std::min(min_reset_after, p.reset_counter);
    if (usable(p)) {
      ++after_usable;
      if (first_new_us < 0) first_new_us = p.utime;
    }
  }
  EXPECT_GT(after, 30) << "the respawned SLAM published (almost) no poses";
  EXPECT_GT(after_usable, 0) << "the respawned SLAM never tracked";
  EXPECT_GT(min_reset_after, max_reset_before);
  ASSERT_GE(last_old_us, 0);
  // The design (modules/flight/README.md): no usable pose for the mission's estimate_timeout_s
  // (config/test: 1 s) -> FAILSAFE: hover, then land; a pose with a new reset counter in time
  // -> the visual frame is re-aligned and the flight goes on on VISION.
  const double gap_s = first_new_us < 0 ? 1e9 : (first_new_us - last_old_us) * 1e-6;
  // A failsafe caused by the kill comes within the timeout of the last old pose (plus margin
  // for the latency of its detection); a later one is another event (e.g. tracking lost).
  const TelemetrySample* failsafe_at = rec.First(T::MISSION_FAILSAFE, last_old_us);
  const bool failsafe = failsafe_at && failsafe_at->utime <= last_old_us + 3000000;
  if (gap_s > 1.0) {
    EXPECT_TRUE(failsafe) << "no pose for " << gap_s << " s and no failsafe: " << states;
  } else if (gap_s < 0.7) {  // the 0.3 s margin covers the new pose's processing latency
    EXPECT_FALSE(failsafe) << "a new pose " << gap_s << " s after the last: " << states;
  }
  if (failsafe) {
    EXPECT_NE(states.find("FLYING FAILSAFE LANDING LANDED"), std::string::npos) << states;
    EXPECT_EQ(landed->source, T::SOURCE_NONE);
  } else {
    // Went on on VISION with the new map for at least 5 s after the kill.
    double vision_s = 0;
    for (std::size_t i = 1; i < rec.telemetry.size(); ++i) {
      const auto& t = rec.telemetry[i - 1];
      if (t.utime > last_old_us && t.source == T::SOURCE_VISION && t.state != T::MISSION_FAILSAFE) {
        vision_s += (rec.telemetry[i].utime - t.utime) * 1e-6;
      }
    }
    EXPECT_GT(vision_s, 5.0) << states;
    if (!failsafe_at) {
      EXPECT_NE(states.find("TAKING_OFF FLYING RETURNING LANDING LANDED"), std::string::npos) << states;
      EXPECT_EQ(landed->source, T::SOURCE_VISION);
      // Flown home on the new map, re-aligned: landed where it took off.
      const Eigen::Vector3d off = rec.TruthAt(landed->utime) - rec.truth.front().position_m;
      EXPECT_LT(off.head<2>().norm(), 2.0) << off.transpose();
    } else {
      std::cout << "a later failsafe, " << (failsafe_at->utime - last_old_us) * 1e-6
                << " s after the kill (not caused by it)\n";
    }
  }
  std::cout << "respawn: " << after << " poses from the respawned evp-slam (" << after_usable
            << " usable, first " << gap_s << " s after the last usable pose of the killed one; "
            << "reset counter " << min_reset_after << " after, " << max_reset_before
            << " before); " << (failsafe ? "failsafe at the kill: hovered and landed on NONE"
                                         : "no failsafe at the kill: re-aligned, went on on VISION")
            << "\nstates: " << states << "\n";
}

}  // namespace
}  // namespace evp::system_test
