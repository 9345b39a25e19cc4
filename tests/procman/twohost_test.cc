// Two hosts: network namespaces "drone" and "base" joined by a veth pair with a multicast
// route over it. A deputy in each, the sheriff on the base, one config across both.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "support/netns.h"
#include "test_processes.h"

namespace evp::procman::test {
namespace {

const char* kUrl = "udpm://239.255.76.67:7667?ttl=1";

/// The network namespace inode of a process, or 0.
ino_t NetnsOf(pid_t pid) {
  struct stat st {};
  if (stat(("/proc/" + std::to_string(pid) + "/ns/net").c_str(), &st) != 0) return 0;
  return st.st_ino;
}

/// The processes in a named namespace (ip netns pids), sorted.
std::vector<pid_t> NetnsPids(const std::string& name) {
  std::vector<pid_t> pids;
  FILE* f = popen(("ip netns pids " + name).c_str(), "r");
  if (!f) return pids;
  int pid = 0;
  while (std::fscanf(f, "%d", &pid) == 1) pids.push_back(pid);
  pclose(f);
  std::sort(pids.begin(), pids.end());
  return pids;
}

ino_t NetnsNamed(const std::string& name) {
  struct stat st {};
  if (stat(("/run/netns/" + name).c_str(), &st) != 0) return 0;
  return st.st_ino;
}

TEST(TwoHosts, SheriffOnBaseRunsScriptsOnDroneAndBase) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  evp::test::ScopedNetns drone_ns("evp-pm-drone");
  evp::test::ScopedNetns base_ns("evp-pm-base");
  ASSERT_TRUE(drone_ns.ok() && base_ns.ok());
  ASSERT_TRUE(evp::test::ConnectVeth(drone_ns, base_ns));
  const TempDir temp;
  const std::string dir = temp.path();
  const std::string config = dir + "/two.pmd";
  WriteFile(config,
            "group \"drone\" {\n"
            "  cmd \"camera\" { deputy = \"drone\"; exec = \"sleep 3151\"; auto_respawn = \"true\"; }\n"
            "  cmd \"hello\" { deputy = \"drone\"; exec = \"bash -c 'echo $0 > " + dir + "/drone.txt' from-drone\"; }\n"
            "}\n"
            "group \"base\" {\n"
            "  cmd \"slam\" { deputy = \"base\"; exec = \"sleep 3152\"; }\n"
            "}\n"
            "cmd \"mission\" { deputy = \"base\"; exec = \"bash -c 'sleep 0.5; echo mission-done > " + dir + "/base.txt'\"; }\n"
            "script \"start-all\" { start group \"base\" wait \"running\"; start group \"drone\" wait \"running\"; }\n"
            "script \"sim-mission\" { run_script \"start-all\"; wait ms 200; start cmd \"mission\" wait \"stopped\"; }\n"
            "script \"stop-all\" { stop group \"drone\" wait \"stopped\"; stop everything wait \"stopped\"; }\n");
  const std::string bin = BinDir();
  ChildProcess drone({"ip", "netns", "exec", drone_ns.name(), bin + "/evp-deputy", "-i", "drone",
                      "-u", kUrl}, dir + "/drone.log");
  ChildProcess base({"ip", "netns", "exec", base_ns.name(), bin + "/evp-deputy", "-i", "base",
                     "-u", kUrl}, dir + "/base.log");
  ASSERT_TRUE(drone.WaitForOutput("ready", 5000)) << drone.Output();
  ASSERT_TRUE(base.WaitForOutput("ready", 5000)) << base.Output();
  ChildProcess mission({"ip", "netns", "exec", base_ns.name(), bin + "/evp-sheriff", "-n", "-u",
                        kUrl, config, "sim-mission"}, dir + "/mission.log");
  ASSERT_EQ(mission.ExitCode(30000), 0) << mission.Output();
  const std::string out = mission.Output();
  EXPECT_NE(out.find("deputy 'drone' found"), std::string::npos) << out;
  EXPECT_NE(out.find("[drone] camera: Running"), std::string::npos) << out;
  EXPECT_NE(out.find("[base] mission: Stopped (OK)"), std::string::npos) << out;
  EXPECT_EQ(ReadFile(dir + "/drone.txt"), "from-drone\n");
  EXPECT_EQ(ReadFile(dir + "/base.txt"), "mission-done\n");
  // Each command runs in its host's namespace.
  const auto camera = FindProcesses("sleep 3151");
  const auto slam = FindProcesses("sleep 3152");
  ASSERT_EQ(camera.size(), 1u);
  ASSERT_EQ(slam.size(), 1u);
  EXPECT_EQ(NetnsOf(camera[0]), NetnsNamed(drone_ns.name()));
  EXPECT_EQ(NetnsOf(slam[0]), NetnsNamed(base_ns.name()));
  // Kill the drone's camera: its deputy respawns it.
  kill(camera[0], SIGKILL);
  EXPECT_TRUE(Eventually([&] {
    auto now = FindProcesses("sleep 3151");
    return now.size() == 1 && now[0] != camera[0];
  }, 3000));
  ChildProcess stop({"ip", "netns", "exec", base_ns.name(), bin + "/evp-sheriff", "-n", "-u", kUrl,
                     config, "stop-all"}, dir + "/stop.log");
  ASSERT_EQ(stop.ExitCode(30000), 0) << stop.Output();
  EXPECT_TRUE(FindProcesses("sleep 3151").empty());
  EXPECT_TRUE(FindProcesses("sleep 3152").empty());
  drone.Signal(SIGTERM);
  base.Signal(SIGTERM);
  EXPECT_EQ(drone.ExitCode(5000), 0) << drone.Output();
  EXPECT_EQ(base.ExitCode(5000), 0) << base.Output();
}

}  // namespace
}  // namespace evp::procman::test

namespace evp::procman::test {
namespace {

// procman/evp.pmd itself across two hosts, with stand-ins for the EVP programs on the
// deputies' PATH (the full-system run needs the real programs).
TEST(TwoHosts, ProjectConfigSimMissionAndStopAll) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  const char* src = std::getenv("EVP_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  evp::test::ScopedNetns drone_ns("evp-pm-drone");
  evp::test::ScopedNetns base_ns("evp-pm-base");
  ASSERT_TRUE(drone_ns.ok() && base_ns.ok());
  ASSERT_TRUE(evp::test::ConnectVeth(drone_ns, base_ns));
  const TempDir temp;
  const std::string dir = temp.path();
  const std::string fake_bin = dir + "/bin";
  mkdir(fake_bin.c_str(), 0755);
  WriteFakeEvpPrograms(fake_bin);
  setenv("EVP_PM_TEST_DIR", dir.c_str(), 1);
  setenv("PATH", (fake_bin + ":" + std::getenv("PATH")).c_str(), 1);
  const std::string bin = BinDir();
  const std::string config = std::string(src) + "/procman/evp.pmd";
  ChildProcess drone({"ip", "netns", "exec", drone_ns.name(), bin + "/evp-deputy", "-i", "drone",
                      "-u", kUrl}, dir + "/drone.log");
  ChildProcess base({"ip", "netns", "exec", base_ns.name(), bin + "/evp-deputy", "-i", "base",
                     "-u", kUrl}, dir + "/base.log");
  ASSERT_TRUE(drone.WaitForOutput("ready", 5000)) << drone.Output();
  ASSERT_TRUE(base.WaitForOutput("ready", 5000)) << base.Output();
  ChildProcess mission({"ip", "netns", "exec", base_ns.name(), bin + "/evp-sheriff", "-n", "-u",
                        kUrl, config, "sim-mission"}, dir + "/mission.log");
  ASSERT_EQ(mission.ExitCode(40000), 0) << mission.Output();
  EXPECT_EQ(ReadFile(dir + "/mission.done"), "done\n") << mission.Output();
  EXPECT_NE(mission.Output().find("[base] mission: Stopped (OK)"), std::string::npos);
  for (const char* name : {"evp-camera", "evp-flight", "evp-slam", "evp-record", "evp-fly-mission"}) {
    EXPECT_EQ(ReadFile(dir + "/" + name + ".args").rfind("--config config/", 0), 0u) << name;
  }
  auto running = [&](const char* name) { return FindProcesses("/bin/bash " + fake_bin + "/" + name); };
  for (const char* name : {"evp-camera", "evp-flight"}) {
    ASSERT_EQ(running(name).size(), 1u) << name;
    EXPECT_EQ(NetnsOf(running(name)[0]), NetnsNamed(drone_ns.name())) << name;
  }
  for (const char* name : {"evp-slam", "evp-record"}) {
    ASSERT_EQ(running(name).size(), 1u) << name;
    EXPECT_EQ(NetnsOf(running(name)[0]), NetnsNamed(base_ns.name())) << name;
  }
  // SLAM crashes mid-flight: the base deputy respawns it (auto_respawn).
  const pid_t slam = running("evp-slam")[0];
  kill(slam, SIGKILL);
  EXPECT_TRUE(Eventually([&] {
    auto now = running("evp-slam");
    return now.size() == 1 && now[0] != slam;
  }, 3000));
  ChildProcess stop({"ip", "netns", "exec", base_ns.name(), bin + "/evp-sheriff", "-n", "-u", kUrl,
                     config, "stop-all"}, dir + "/stop.log");
  ASSERT_EQ(stop.ExitCode(40000), 0) << stop.Output();
  EXPECT_EQ(stop.Output().find("Stopped (Error)"), std::string::npos) << stop.Output();
  for (const char* name : {"evp-camera", "evp-flight", "evp-slam", "evp-record", "evp-fly-mission"}) {
    EXPECT_TRUE(running(name).empty()) << name;
  }
  // Only the deputies are left in the namespaces.
  EXPECT_EQ(NetnsPids(drone_ns.name()), std::vector<pid_t>{drone.pid()});
  EXPECT_EQ(NetnsPids(base_ns.name()), std::vector<pid_t>{base.pid()});
  drone.Signal(SIGTERM);
  base.Signal(SIGTERM);
  EXPECT_EQ(drone.ExitCode(5000), 0);
  EXPECT_EQ(base.ExitCode(5000), 0);
}

}  // namespace
}  // namespace evp::procman::test
