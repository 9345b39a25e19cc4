// evp-deputy and evp-sheriff as programs over LCM multicast, inside a private network
// namespace (loopback only): scripts, stop-all, lone-ranger mode, duplicate deputies, a second
// sheriff, and deputy shutdown.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <sys/stat.h>

#include <string>

#include "support/netns.h"
#include "test_processes.h"

namespace evp::procman::test {
namespace {

// Marker arguments no other test uses, to find our processes in /proc.
std::string Config(const std::string& dir, const std::string& deputy) {
  return "group \"g\" {\n"
         "  cmd \"sleeper\" { deputy = \"" + deputy + "\"; exec = \"sleep 3141\"; }\n"
         "  cmd \"tree\" { deputy = \"" + deputy + "\"; exec = \"bash -c 'sleep 3142 & sleep 3143'\"; }\n"
         "  cmd \"stubborn\" { deputy = \"" + deputy + "\"; exec = \"bash -c 'trap \\\"\\\" INT; sleep 3144; true'\"; stop_time_allowed = 1; }\n"
         "}\n"
         "cmd \"writer\" { deputy = \"" + deputy + "\"; exec = \"bash -c 'echo written-by-procman > " + dir + "/out.txt'\"; }\n"
         "script \"go\" {\n"
         "  start group \"g\" wait \"running\";\n"
         "  start cmd \"writer\" wait \"stopped\";\n"
         "}\n"
         "script \"stop-all\" { stop everything wait \"stopped\"; }\n"
         "script \"hold\" { start cmd \"sleeper\" wait \"running\"; wait cmd \"sleeper\" status \"stopped\"; }\n";
}

int CountMarkers() {
  int n = 0;
  for (const char* m : {"sleep 3141", "sleep 3142", "sleep 3143", "sleep 3144",
                        "bash -c sleep 3142", "bash -c trap", "sleep 3145",
                        "bash -c echo hello-table"}) {
    n += static_cast<int>(FindProcesses(m).size());
  }
  return n;
}

class SystemTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_.path();
    ASSERT_FALSE(dir_.empty());
    config_ = dir_ + "/test.pmd";
    WriteFile(config_, Config(dir_, "localhost"));
    setenv("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0", 1);
  }
  void TearDown() override {
    Eventually([] { return CountMarkers() == 0; }, 3000);
    EXPECT_EQ(CountMarkers(), 0) << "processes left behind";
  }
  std::string Deputy() const { return BinDir() + "/evp-deputy"; }
  std::string Sheriff() const { return BinDir() + "/evp-sheriff"; }
  TempDir temp_;
  std::string dir_;
  std::string config_;
};

TEST_F(SystemTest, ScriptRunsToCompletionAndStopAllLeavesNoProcess) {
  EVP_REQUIRE_NETNS();
  ChildProcess deputy({Deputy(), "-i", "localhost"}, dir_ + "/deputy.log");
  ASSERT_TRUE(deputy.WaitForOutput("ready", 5000)) << deputy.Output();
  ChildProcess go({Sheriff(), "-n", config_, "go"}, dir_ + "/go.log");
  ASSERT_EQ(go.ExitCode(20000), 0) << go.Output();
  EXPECT_EQ(ReadFile(dir_ + "/out.txt"), "written-by-procman\n");
  const std::string out = go.Output();
  EXPECT_NE(out.find("[localhost] sleeper: Running"), std::string::npos) << out;
  EXPECT_NE(out.find("[localhost] writer: Stopped (OK)"), std::string::npos) << out;
  EXPECT_NE(out.find("script \"go\" finished"), std::string::npos) << out;
  // The commands outlive the sheriff.
  EXPECT_TRUE(Eventually([] {
    return FindProcesses("sleep 3141").size() == 1 && FindProcesses("sleep 3142").size() == 1 &&
           FindProcesses("sleep 3144").size() == 1;
  }, 2000));
  // A new sheriff adopts them (no restart) and stops them all.
  const pid_t sleeper = FindProcesses("sleep 3141")[0];
  ChildProcess stop({Sheriff(), "-n", config_, "--script", "stop-all"}, dir_ + "/stop.log");
  ASSERT_EQ(stop.ExitCode(20000), 0) << stop.Output();
  const std::string so = stop.Output();
  EXPECT_NE(so.find("[localhost] sleeper: Running (pid " + std::to_string(sleeper) + ")"),
            std::string::npos) << so;
  EXPECT_NE(so.find("[localhost] stubborn: Stopped (OK)"), std::string::npos) << so;
  EXPECT_TRUE(Eventually([] { return CountMarkers() == 0; }, 2000)) << CountMarkers();
  deputy.Signal(SIGTERM);
  EXPECT_EQ(deputy.ExitCode(5000), 0) << deputy.Output();
}

TEST_F(SystemTest, LoneRangerRunsItsOwnDeputyAndStopsItsCommandsOnExit) {
  EVP_REQUIRE_NETNS();
  ChildProcess go({Sheriff(), "-l", "-n", "--on-script-complete", "exit", config_, "go"},
                  dir_ + "/go.log");
  ASSERT_EQ(go.ExitCode(25000), 0) << go.Output();
  EXPECT_EQ(ReadFile(dir_ + "/out.txt"), "written-by-procman\n");
  EXPECT_NE(go.Output().find("deputy 'localhost' found"), std::string::npos) << go.Output();
  EXPECT_TRUE(Eventually([] { return CountMarkers() == 0; }, 2000)) << CountMarkers();  // the local deputy took its commands with it
  EXPECT_TRUE(FindProcesses(BinDir() + "/evp-deputy -i localhost").empty());
}

TEST_F(SystemTest, LoneRangerStopsItsDeputyOnSigint) {
  EVP_REQUIRE_NETNS();
  ChildProcess hold({Sheriff(), "-l", "-n", config_, "hold"}, dir_ + "/hold.log");
  ASSERT_TRUE(hold.WaitForOutput("sleeper: Running", 10000)) << hold.Output();
  // Reported running once forked; its command line is sleep's once it has exec'd.
  ASSERT_TRUE(Eventually([] { return FindProcesses("sleep 3141").size() == 1; }, 2000));
  hold.Signal(SIGINT);
  EXPECT_EQ(hold.ExitCode(5000), 0) << hold.Output();
  EXPECT_TRUE(FindProcesses("sleep 3141").empty());
  EXPECT_TRUE(FindProcesses(BinDir() + "/evp-deputy -i localhost").empty());
}

TEST_F(SystemTest, OnScriptCompleteObserveKeepsWatching) {
  EVP_REQUIRE_NETNS();
  ChildProcess deputy({Deputy(), "-i", "localhost"}, dir_ + "/deputy.log");
  ASSERT_TRUE(deputy.WaitForOutput("ready", 5000));
  ChildProcess go({Sheriff(), "-n", "--on-script-complete", "observe", config_, "go"},
                  dir_ + "/go.log");
  ASSERT_TRUE(go.WaitForOutput("now an observer", 20000)) << go.Output();
  EXPECT_EQ(go.ExitCode(1500), -2);  // still watching
  // Another sheriff's orders do not demote an observer again; it reports what happens.
  ChildProcess stop({Sheriff(), "-n", config_, "stop-all"}, dir_ + "/stop.log");
  EXPECT_EQ(stop.ExitCode(20000), 0) << stop.Output();
  EXPECT_TRUE(go.WaitForOutput("[localhost] sleeper: Stopped (OK)", 5000)) << go.Output();
  EXPECT_EQ(go.Output().find("another sheriff"), std::string::npos) << go.Output();
  go.Signal(SIGINT);
  EXPECT_EQ(go.ExitCode(5000), 0);
  deputy.Signal(SIGINT);
  EXPECT_EQ(deputy.ExitCode(5000), 0);
}

TEST_F(SystemTest, DuplicateDeputyExitsWithCode2) {
  EVP_REQUIRE_NETNS();
  ChildProcess first({Deputy(), "--id", "twin"}, dir_ + "/first.log");
  ASSERT_TRUE(first.WaitForOutput("ready", 5000));
  ChildProcess second({Deputy(), "--id", "twin"}, dir_ + "/second.log");
  EXPECT_EQ(second.ExitCode(5000), 2) << second.Output();
  EXPECT_NE(second.Output().find("another deputy"), std::string::npos);
  EXPECT_EQ(first.ExitCode(0), -2);  // still running
  first.Signal(SIGINT);
  EXPECT_EQ(first.ExitCode(5000), 0);
}

TEST_F(SystemTest, SecondSheriffBecomesObserver) {
  EVP_REQUIRE_NETNS();
  ChildProcess deputy({Deputy(), "-i", "localhost"}, dir_ + "/deputy.log");
  ASSERT_TRUE(deputy.WaitForOutput("ready", 5000));
  ChildProcess first({Sheriff(), "-n", config_, "hold"}, dir_ + "/first.log");
  ASSERT_TRUE(first.WaitForOutput("sleeper: Running", 10000)) << first.Output();
  ChildProcess second({Sheriff(), "-n", config_, "go"}, dir_ + "/second.log");
  EXPECT_EQ(second.ExitCode(10000), 0) << second.Output();
  EXPECT_NE(second.Output().find("another sheriff"), std::string::npos) << second.Output();
  EXPECT_NE(second.Output().find("abandoned"), std::string::npos) << second.Output();
  EXPECT_TRUE(FindProcesses("sleep 3142").empty());  // the second one never gave an order
  EXPECT_EQ(first.Output().find("another sheriff"), std::string::npos) << first.Output();
  first.Signal(SIGINT);
  EXPECT_EQ(first.ExitCode(5000), 0);
  ChildProcess stop({Sheriff(), "-n", config_, "stop-all"}, dir_ + "/stop.log");
  EXPECT_EQ(stop.ExitCode(20000), 0) << stop.Output();
  deputy.Signal(SIGINT);
  EXPECT_EQ(deputy.ExitCode(5000), 0);
}

TEST_F(SystemTest, DeputyStopsEverythingOnSigquitWithinOneSecond) {
  EVP_REQUIRE_NETNS();
  ChildProcess deputy({Deputy(), "-i", "localhost", "-v", "-l", dir_ + "/deputy-file.log"},
                      dir_ + "/deputy.log");
  ChildProcess go({Sheriff(), "-n", config_, "go"}, dir_ + "/go.log");
  ASSERT_EQ(go.ExitCode(20000), 0) << go.Output();
  ASSERT_TRUE(Eventually([] { return FindProcesses("sleep 3144").size() == 1; }, 2000));  // ignores SIGINT
  const auto t0 = std::chrono::steady_clock::now();
  deputy.Signal(SIGQUIT);
  EXPECT_EQ(deputy.ExitCode(5000), 0);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(2500));
  EXPECT_TRUE(Eventually([] { return CountMarkers() == 0; }, 2000)) << CountMarkers();
  EXPECT_NE(ReadFile(dir_ + "/deputy-file.log").find("stopping every command"), std::string::npos);
}

// procman/evp-local.pmd on one host with -l, with stand-ins for the EVP programs on PATH.
TEST_F(SystemTest, LocalProjectConfigSimMissionWithLoneRanger) {
  EVP_REQUIRE_NETNS();
  const char* src = std::getenv("EVP_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  const std::string fake_bin = dir_ + "/bin";
  mkdir(fake_bin.c_str(), 0755);
  WriteFakeEvpPrograms(fake_bin);
  setenv("EVP_PM_TEST_DIR", dir_.c_str(), 1);
  const std::string old_path = std::getenv("PATH");
  setenv("PATH", (fake_bin + ":" + old_path).c_str(), 1);
  ChildProcess go({Sheriff(), "-l", "-n", std::string(src) + "/procman/evp-local.pmd",
                   "sim-mission"}, dir_ + "/go.log");
  setenv("PATH", old_path.c_str(), 1);
  ASSERT_EQ(go.ExitCode(40000), 0) << go.Output();
  EXPECT_EQ(ReadFile(dir_ + "/mission.done"), "done\n") << go.Output();
  const std::string out = go.Output();
  for (const char* id : {"camera", "flight", "slam", "recorder"}) {
    EXPECT_NE(out.find(std::string("[localhost] ") + id + ": Running"), std::string::npos) << id;
  }
  EXPECT_EQ(out.find("Stopped (Error)"), std::string::npos) << out;
  for (const char* name : {"evp-camera", "evp-flight", "evp-slam", "evp-record", "evp-fly-mission"}) {
    EXPECT_EQ(ReadFile(dir_ + "/" + name + ".args").rfind("--config config/", 0), 0u) << name;
    EXPECT_TRUE(FindProcesses("/bin/bash " + fake_bin + "/" + name).empty()) << name;
  }
}

/// The sheriff in a pseudo-terminal: reads what it draws, types commands.
class Terminal {
 public:
  explicit Terminal(const std::vector<std::string>& argv) {
    std::vector<std::string> copy = argv;
    std::vector<char*> args;
    for (auto& a : copy) args.push_back(a.data());
    args.push_back(nullptr);
    pid_ = forkpty(&master_, nullptr, nullptr, nullptr);
    if (pid_ == 0) {
      execv(args[0], args.data());
      _exit(127);
    }
    fcntl(master_, F_SETFL, fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  ~Terminal() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      int st;
      waitpid(pid_, &st, 0);
    }
    close(master_);
  }
  void Type(const std::string& line) {
    const std::string text = line + "\n";
    ASSERT_EQ(write(master_, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  }
  /// The last table drawn (after the last clear-screen), once `pred` holds for it.
  template <class Pred>
  bool WaitForScreen(Pred pred, int timeout_ms) {
    return Eventually([&] {
      char buf[4096];
      ssize_t n;
      while ((n = read(master_, buf, sizeof(buf))) > 0) all_.append(buf, static_cast<size_t>(n));
      const std::size_t cls = all_.rfind("\033[H\033[2J");
      screen_ = cls == std::string::npos ? all_ : all_.substr(cls);
      return pred(screen_);
    }, timeout_ms);
  }
  /// The row of command `id` in the last table.
  std::string Row(const std::string& id) const {
    const std::size_t at = screen_.find("\n" + id + " ");
    if (at == std::string::npos) return "";
    return screen_.substr(at + 1, screen_.find('\n', at + 1) - at - 1);
  }
  int ExitCode(int timeout_ms) {
    int st = 0;
    const bool done = Eventually([&] { return waitpid(pid_, &st, WNOHANG) == pid_; }, timeout_ms);
    if (!done) return -2;
    exited_ = true;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }
  const std::string& screen() const { return screen_; }

 private:
  int master_ = -1;
  pid_t pid_ = -1;
  bool exited_ = false;
  std::string all_;
  std::string screen_;
};

TEST_F(SystemTest, TerminalStatusTableAndCommands) {
  EVP_REQUIRE_NETNS();
  WriteFile(config_,
            "group \"g\" {\n"
            "  cmd \"talker\" { deputy = \"localhost\"; exec = \"bash -c 'echo hello-table; sleep 3145'\"; }\n"
            "  cmd \"sleeper\" { deputy = \"localhost\"; exec = \"sleep 3141\"; }\n"
            "}\n");
  ChildProcess deputy({Deputy(), "-i", "localhost"}, dir_ + "/deputy.log");
  ASSERT_TRUE(deputy.WaitForOutput("ready", 5000));
  Terminal term({Sheriff(), config_});
  ASSERT_TRUE(term.WaitForScreen([](const std::string& s) {
    return s.find("deputies: localhost") != std::string::npos;
  }, 8000)) << term.screen();
  for (const char* col : {"COMMAND", "DEPUTY", "GROUP", "STATUS", "PID", "CPU%", "MEM", "LAST OUTPUT"}) {
    EXPECT_NE(term.screen().find(col), std::string::npos) << col;
  }
  term.Type("start g");
  ASSERT_TRUE(term.WaitForScreen([&](const std::string&) {
    return term.Row("talker").find("Running") != std::string::npos &&
           term.Row("talker").find("hello-table") != std::string::npos &&
           term.Row("sleeper").find("Running") != std::string::npos;
  }, 10000)) << term.screen();
  EXPECT_NE(term.Row("sleeper").find("localhost"), std::string::npos) << term.Row("sleeper");
  ASSERT_TRUE(Eventually([] { return FindProcesses("sleep 3141").size() == 1; }, 2000));
  const std::vector<pid_t> first = FindProcesses("sleep 3141");
  EXPECT_NE(term.Row("sleeper").find(std::to_string(first[0])), std::string::npos);
  term.Type("restart sleeper");
  ASSERT_TRUE(Eventually([&] {
    auto now = FindProcesses("sleep 3141");
    return now.size() == 1 && now[0] != first[0];
  }, 5000));
  term.Type("stop everything");
  ASSERT_TRUE(term.WaitForScreen([&](const std::string&) {
    return term.Row("talker").find("Stopped (OK)") != std::string::npos &&
           term.Row("sleeper").find("Stopped (OK)") != std::string::npos;
  }, 10000)) << term.screen();
  term.Type("start nothing-like-this");
  ASSERT_TRUE(term.WaitForScreen([](const std::string& s) {
    return s.find("no command or group \"nothing-like-this\"") != std::string::npos;
  }, 5000)) << term.screen();
  term.Type("quit");
  EXPECT_EQ(term.ExitCode(5000), 0);
  EXPECT_TRUE(Eventually([] { return CountMarkers() == 0; }, 2000)) << CountMarkers();
  deputy.Signal(SIGINT);
  EXPECT_EQ(deputy.ExitCode(5000), 0);
}

TEST_F(SystemTest, CommandLineErrors) {
  ChildProcess nogui({Sheriff(), "-n", config_}, dir_ + "/a.log");
  EXPECT_EQ(nogui.ExitCode(5000), 1);
  EXPECT_NE(nogui.Output().find("needs a script"), std::string::npos);
  ChildProcess noscript({Sheriff(), "-n", config_, "absent"}, dir_ + "/b.log");
  EXPECT_EQ(noscript.ExitCode(5000), 1);
  EXPECT_NE(noscript.Output().find("no script \"absent\""), std::string::npos);
  WriteFile(dir_ + "/bad.pmd", "cmd \"x\" {\n  exec = \"a\"\n}\n");
  ChildProcess bad({Sheriff(), "-n", dir_ + "/bad.pmd", "go"}, dir_ + "/c.log");
  EXPECT_EQ(bad.ExitCode(5000), 1);
  EXPECT_NE(bad.Output().find("bad.pmd:3:1: expected ';'"), std::string::npos) << bad.Output();
  ChildProcess observer({Sheriff(), "-o", config_, "go"}, dir_ + "/f.log");
  EXPECT_EQ(observer.ExitCode(5000), 1);
  EXPECT_NE(observer.Output().find("cannot run a script"), std::string::npos);
  ChildProcess both({Sheriff(), "--script", "go", config_, "stop-all"}, dir_ + "/g.log");
  EXPECT_EQ(both.ExitCode(5000), 1);
  ChildProcess on({Sheriff(), "--on-script-complete", "sometimes", config_, "go"}, dir_ + "/h.log");
  EXPECT_EQ(on.ExitCode(5000), 1);
  ChildProcess help({Deputy(), "--help"}, dir_ + "/d.log");
  EXPECT_EQ(help.ExitCode(5000), 0);
  EXPECT_NE(help.Output().find("--lcmurl"), std::string::npos);
  ChildProcess wrong({Deputy(), "--bogus"}, dir_ + "/e.log");
  EXPECT_EQ(wrong.ExitCode(5000), 1);
}

}  // namespace
}  // namespace evp::procman::test
