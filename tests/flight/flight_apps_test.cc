// evp-flight and evp-mission as processes over real UDP multicast, in a private network
// namespace: refusals and acceptances with exit codes, the mission flown, a clean SIGINT stop.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "evp/common/time.h"
#include "support/netns.h"

namespace {

std::string Bin(const std::string& name) {
  const char* dir = std::getenv("EVP_BIN_DIR");
  return std::string(dir ? dir : "bin") + "/" + name;
}
std::string Src(const std::string& path) {
  const char* dir = std::getenv("EVP_SOURCE_DIR");
  return std::string(dir ? dir : ".") + "/" + path;
}
std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs evp-mission with `args`; returns its exit status, `out` gets its stdout.
int Mission(const std::string& args, std::string* out) {
  const std::string file = ::testing::TempDir() + "/evp_mission_out.txt";
  const int rc = std::system((Bin("evp-mission") + " " + args + " > " + file + " 2>&1").c_str());
  *out = Slurp(file);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(FlightApps, MissionCommandsOverMulticastAndCleanStop) {
  EVP_REQUIRE_NETNS();
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0", 1);
  std::string out;
  // Nobody listening: no acknowledgement.
  EXPECT_EQ(Mission("start --timeout 0.5", &out), 2) << out;
  // The SLAM's map commands need the map's path.
  EXPECT_EQ(Mission("save-map", &out), 3) << out;
  EXPECT_EQ(Mission("load-map /tmp/m.evpmap --pose-timeout 1", &out), 3) << out;

  const std::string log = ::testing::TempDir() + "/evp_flight_out.txt";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string bin = Bin("evp-flight");
    freopen(log.c_str(), "w", stdout);
    freopen((log + ".err").c_str(), "w", stderr);
    execl(bin.c_str(), bin.c_str(), "--speed", "4", "--seed", "3", static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  EXPECT_EQ(Mission("start", &out), 1) << out;
  EXPECT_NE(out.find("refused by evp-flight: start while not configured"), std::string::npos) << out;
  EXPECT_EQ(Mission("resume", &out), 1) << out;
  EXPECT_NE(out.find("resume without a paused mission"), std::string::npos) << out;
  // Map commands are evp-slam's: the drone does not answer them (nor refuses them).
  EXPECT_EQ(Mission("load-map /tmp/m.evpmap --from evp-flight --timeout 0.5", &out), 2) << out;

  const std::string bad = ::testing::TempDir() + "/bad_mission.yaml";
  std::ofstream(bad) << "pattern: circle\ncircle_radius: 2\n";
  EXPECT_EQ(Mission("configure " + bad, &out), 3) << out;  // unknown key, never sent
  std::ofstream(bad) << "pattern: circle\naltitude_m: 500\n";
  EXPECT_EQ(Mission("configure " + bad, &out), 1) << out;  // refused by the drone
  EXPECT_NE(out.find("altitude_m 500 m out of range"), std::string::npos) << out;

  EXPECT_EQ(Mission("configure " + Src("config/flight/circle.yaml"), &out), 0) << out;
  EXPECT_EQ(Mission("start", &out), 0) << out;
  EXPECT_EQ(Mission("start", &out), 1) << out;  // already airborne
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_EQ(Mission("stop", &out), 0) << out;
  EXPECT_EQ(Mission("resume", &out), 0) << out;
  EXPECT_EQ(Mission("land", &out), 0) << out;

  const int64_t t0 = evp::MonotonicUs();
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  const double took_s = (evp::MonotonicUs() - t0) * 1e-6;
  std::printf("evp-flight stopped %.2f s after SIGINT\n", took_s);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_LT(took_s, 2.0);
  const std::string printed = Slurp(log);
  EXPECT_NE(printed.find("# evp-flight effective config"), std::string::npos);
  const std::string events = Slurp(log + ".err");
  EXPECT_NE(events.find("TAKING_OFF -> FLYING"), std::string::npos) << events;
  EXPECT_NE(events.find("FLYING -> PAUSED"), std::string::npos) << events;
  EXPECT_NE(events.find("-> LANDING"), std::string::npos) << events;
}

TEST(FlightApps, FlyMissionRefusesABadSettleTimeBeforeSendingAnything) {
  EVP_REQUIRE_NETNS();  // were the check missing, evp-mission would talk over multicast
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0", 1);
  const std::string file = ::testing::TempDir() + "/evp_fly_mission_out.txt";
  for (const char* bad : {"abc", "-1", "nan", "4s", "1e3"}) {
    const std::string cmd = "EVP_VISION_SETTLE_S='" + std::string(bad) + "' PATH=" + Bin("") +
                            ":$PATH " + Bin("evp-fly-mission") + " > " + file + " 2>&1";
    const int rc = std::system(cmd.c_str());
    const std::string out = Slurp(file);
    ASSERT_TRUE(WIFEXITED(rc));
    EXPECT_EQ(WEXITSTATUS(rc), 2) << bad << ": " << out;
    EXPECT_NE(out.find("EVP_VISION_SETTLE_S must be a number of seconds >= 0, got '" +
                       std::string(bad) + "'"),
              std::string::npos)
        << out;
  }
}

}  // namespace
