// evp-viewer over real UDP multicast inside a private network namespace: keyboard commands and
// their acknowledgements in-process, then the program itself fed by a synthetic circle flight,
// once rendering off-screen (--headless-snapshot) and once in a window under Xvfb.
#include "evp/gui/viewer_app.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "evp/common/channels.h"
#include "evp/common/time.h"
#include "evp/gui/viewer_panels.h"
#include "flight_publisher.h"
#include "png_checks.h"
#include "support/netns.h"

namespace evp::gui {
namespace {

constexpr const char* kUrl = "udpm://239.255.76.67:7667?ttl=0";

std::string BinDir() {
  const char* d = std::getenv("EVP_BIN_DIR");
  return d ? d : "bin";
}

bool HaveProgram(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

// Starts `/bin/sh -c command`; returns the pid.
pid_t Spawn(const std::string& command) {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits up to `timeout_s` for `pid`; returns its exit status, or -1 (and kills its process
// group) on timeout.
int WaitExit(pid_t pid, double timeout_s) {
  const int64_t deadline = MonotonicUs() + static_cast<int64_t>(timeout_s * 1e6);
  int status = 0;
  while (MonotonicUs() < deadline) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(-pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

void ExpectViewerImage(const std::string& path, int width, int height) {
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0) << path << " missing";
  EXPECT_GT(st.st_size, 30000) << "suspiciously small PNG";
  mrpt::img::CImage img;
  ASSERT_TRUE(img.loadFromFile(path)) << path;
  ASSERT_EQ(static_cast<int>(img.getWidth()), width);
  ASSERT_EQ(static_cast<int>(img.getHeight()), height);
  EXPECT_GT(test::DistinctColours(img), 20) << "image is (nearly) uniform";
  // The estimated trajectory's colour, in the 3D view (left) and in the plots (right).
  const WindowOptions w;
  const int split = static_cast<int>(width * (1 - w.plots_width));
  const int view_h = static_cast<int>(height * (1 - w.status_height));
  EXPECT_GT(test::CountColour(img, style::kEstimate, 30, 0, 0, split, view_h), 100);
  EXPECT_GT(test::CountColour(img, style::kEstimate, 30, split, 0, width, height), 500);
  EXPECT_GT(test::CountColour(img, style::kTruth, 30, split, 0, width, height), 300);
}

TEST(ViewerApp, KeyCommandsGoOutWithIncreasingIdsAndAcksAreLogged) {
  EVP_REQUIRE_NETNS();
  ViewerOptions o;
  o.transport.lcm_url = kUrl;
  o.first_command_id = 100;
  ViewerApp app(o);
  // The drone: acknowledges each command in TELEMETRY (RESET_SLAM refused).
  transport::TransportOptions to;
  to.lcm_url = kUrl;
  transport::Bus drone(to);
  std::vector<evp::mission_cmd_t> received;
  drone.Subscribe<evp::mission_cmd_t>(
      channels::kMissionCmd,
      [&](const evp::mission_cmd_t& c, const transport::RxInfo&) { received.push_back(c); });
  StopToken stop;
  int rc = -1;
  std::thread viewer([&] { rc = app.RunSnapshot(stop, "gui_inprocess_snapshot.png", 30.0); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(app.SendCommand(*CommandForKey('s')), 100);
  EXPECT_EQ(app.SendCommand(*CommandForKey('x')), 101);
  for (int i = 0; i < 50 && received.size() < 2; ++i) drone.HandleFor(50);
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(received[0].type, evp::mission_cmd_t::TYPE_START);
  EXPECT_EQ(received[1].type, evp::mission_cmd_t::TYPE_RESET_SLAM);
  EXPECT_LT(received[0].command_id, received[1].command_id);
  evp::telemetry_t tm{};
  tm.header.utime = WallTimeUs();
  tm.attitude_wxyz[0] = 1;
  evp::cmd_ack_t a;
  a.command_id = 100;
  a.accepted = true;
  tm.acks.push_back(a);
  a.command_id = 101;
  a.accepted = false;
  a.reason = "not while flying";
  tm.acks.push_back(a);
  tm.num_acks = 2;
  ASSERT_TRUE(drone.Publish(channels::kTelemetry, tm));
  bool accepted = false, refused = false;
  for (int i = 0; i < 40 && !(accepted && refused); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const auto snap = app.model().Snapshot(WallTimeUs());  // keep it alive while iterating
    for (const auto& e : snap->events) {
      accepted |= e.kind == LinkEvent::Kind::kAckAccepted &&
                  e.text.find("#100 START accepted by drone") != std::string::npos;
      refused |=
          e.kind == LinkEvent::Kind::kAckRefused &&
          e.text.find("#101 RESET_SLAM REFUSED by drone: not while flying") != std::string::npos;
    }
  }
  stop.RequestStop();
  viewer.join();
  EXPECT_EQ(rc, 0) << "snapshot after stop";
  EXPECT_TRUE(accepted);
  EXPECT_TRUE(refused);
}

TEST(EvpViewer, RejectsUnknownConfigKeysAndArguments) {
  const std::string bin = BinDir() + "/evp-viewer";
  {
    std::ofstream f("gui_bad_config.yaml");
    f << "window:\n  width: 1000\n  colour: red\n";
  }
  EXPECT_EQ(WaitExit(Spawn(bin + " --config gui_bad_config.yaml >/dev/null 2>&1"), 10), 2);
  EXPECT_EQ(WaitExit(Spawn(bin + " --frobnicate >/dev/null 2>&1"), 10), 2);
  EXPECT_EQ(WaitExit(Spawn(bin + " --after 3 >/dev/null 2>&1"), 10), 2);
}

TEST(EvpViewer, WithoutADisplayTheWindowModeFailsClearly) {
  EXPECT_EQ(WaitExit(Spawn("env -u DISPLAY " + BinDir() +
                           "/evp-viewer --lcm-url memq:// > gui_nodisplay.log 2>&1"),
                     10),
            1);
}

TEST(EvpViewer, HeadlessSnapshotOfACircleFlight) {
  EVP_REQUIRE_NETNS();
  const std::string png = "gui_headless_snapshot.png";
  std::remove(png.c_str());
  const pid_t pid = Spawn(BinDir() + "/evp-viewer --lcm-url '" + std::string(kUrl) +
                          "' --headless-snapshot " + png + " --after 9 > gui_headless.log 2>&1");
  transport::TransportOptions to;
  to.lcm_url = kUrl;
  transport::Bus bus(to);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // let the viewer subscribe first
  // Publish until the viewer has taken its snapshot and exited (about 8.5 s: 42 s of flight at
  // 5x, a whole lap).
  test::FlightScript script;
  script.wall_s = 30.0;
  StopToken stop;
  int poses = 0;
  std::thread publisher([&] { poses = test::PublishCircleFlight(bus, script, stop); });
  const int rc = WaitExit(pid, 25);
  stop.RequestStop();
  publisher.join();
  ASSERT_EQ(rc, 0) << "see gui_headless.log";
  EXPECT_GT(poses, 300);
  ExpectViewerImage(png, 1280, 800);
}

TEST(EvpViewer, WindowUnderXvfbShowsTheFlightAndStopsOnSigint) {
  EVP_REQUIRE_NETNS();
  if (!HaveProgram("xvfb-run") || !HaveProgram("Xvfb") || !HaveProgram("xauth")) {
    GTEST_SKIP() << "Xvfb (xvfb-run, xauth) not installed";
  }
  if (!HaveProgram("import")) GTEST_SKIP() << "ImageMagick import not installed";
  if (!HaveProgram("xdotool")) GTEST_SKIP() << "xdotool not installed";
  const std::string png = "gui_window_screenshot.png";
  const std::string result = "gui_window_result.txt";
  const std::string ready = "gui_window_ready";
  std::remove(png.c_str());
  std::remove(ready.c_str());
  std::remove(result.c_str());
  // Inside the X server: start the viewer, grab the screen after 7 s, then SIGINT it and
  // record its exit code and how long it took to stop.
  std::ostringstream script;
  script << "#!/bin/sh\n"
         << BinDir() << "/evp-viewer --lcm-url '" << kUrl << "' > gui_window.log 2>&1 &\n"
         << "pid=$!\n"
         // Wait for the window, tell the test to start the flight, press keys after 5 s:
         // s (START), x (RESET_SLAM, refused by the fake drone), p (STOP).
         << "wid=$(xdotool search --sync --name 'EVP base station' | head -1)\n"
         << "touch " << ready << "\n"
         << "sleep 5\n"
         << "xdotool windowfocus --sync $wid\n"
         << "for k in s x p; do xdotool key $k; sleep 0.4; done\n"
         << "sleep 2.3\n"
         << "import -window root " << png << "\n"
         << "t0=$(date +%s%N)\n"
         << "kill -INT $pid\n"
         << "wait $pid; rc=$?\n"
         << "t1=$(date +%s%N)\n"
         << "echo \"$rc $(( (t1 - t0) / 1000000 ))\" > " << result << "\n";
  {
    std::ofstream f("gui_window_run.sh");
    f << script.str();
  }
  chmod("gui_window_run.sh", 0755);
  const pid_t pid =
      Spawn("xvfb-run -a -s '-screen 0 1280x800x24' ./gui_window_run.sh > gui_xvfb.log 2>&1");
  transport::TransportOptions to;
  to.lcm_url = kUrl;
  transport::Bus bus(to);
  // The flight starts once the window is up and lasts past the screenshot.
  struct stat st {};
  for (int i = 0; i < 300 && stat(ready.c_str(), &st) != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (stat(ready.c_str(), &st) != 0) {
    WaitExit(pid, 0);  // kills the X server and the viewer
    FAIL() << "no window appeared: see gui_window.log and gui_xvfb.log";
  }
  test::FlightScript flight;
  flight.wall_s = 9.5;
  StopToken stop;
  std::vector<evp::mission_cmd_t> commands;
  test::PublishCircleFlight(bus, flight, stop, &commands);
  ASSERT_EQ(WaitExit(pid, 40), 0) << "see gui_xvfb.log and gui_window.log";
  // The keys pressed in the window went out as MISSION_CMD, ids increasing.
  ASSERT_EQ(commands.size(), 3u) << "keyboard commands received by the drone";
  EXPECT_EQ(commands[0].type, evp::mission_cmd_t::TYPE_START);
  EXPECT_EQ(commands[1].type, evp::mission_cmd_t::TYPE_RESET_SLAM);
  EXPECT_EQ(commands[2].type, evp::mission_cmd_t::TYPE_STOP);
  EXPECT_LT(commands[0].command_id, commands[1].command_id);
  EXPECT_LT(commands[1].command_id, commands[2].command_id);
  std::ifstream f(result);
  int rc = -1, stop_ms = -1;
  ASSERT_TRUE(f >> rc >> stop_ms) << "no result: see gui_window.log";
  EXPECT_EQ(rc, 0) << "evp-viewer exit code after SIGINT";
  EXPECT_LT(stop_ms, 7000) << "evp-viewer took too long to stop";
  ExpectViewerImage(png, 1280, 800);
}

}  // namespace
}  // namespace evp::gui
