// The deputy core with real child processes: start, stop escalation, process trees, orphans,
// respawn back-off, output capture, CPU and memory.
#include "evp/procman/deputy_core.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <functional>
#include <map>
#include <sstream>

#include "evp/common/time.h"
#include "evp/procman/process.h"

namespace evp::procman {
namespace {

/// Drives a DeputyCore like the deputy node does, collecting output per command.
class Harness {
 public:
  Harness() : core_(MakeOptions()) {}

  static DeputyCoreOptions MakeOptions() {
    DeputyCoreOptions o;
    o.deputy_id = "test-deputy";
    return o;
  }

  /// Orders for the given commands (desired run id, force_quit).
  struct Want {
    std::string id;
    std::string exec;
    int32_t runid;
    bool force_quit = false;
    bool auto_respawn = false;
    int stop_signal = SIGINT;
    float stop_time_allowed_s = 7;
  };
  bool Order(const std::vector<Want>& wants, int64_t utime = 0) {
    procman_lcm::orders_t o;
    o.utime = utime ? utime : WallTimeUs();
    o.deputy_id = "test-deputy";
    o.sheriff_id = "test-sheriff";
    for (const Want& w : wants) {
      procman_lcm::cmd_desired_t d;
      d.cmd.command_id = w.id;
      d.cmd.exec_str = w.exec;
      d.cmd.group = "g";
      d.cmd.auto_respawn = w.auto_respawn;
      d.cmd.stop_signal = static_cast<int8_t>(w.stop_signal);
      d.cmd.stop_time_allowed = w.stop_time_allowed_s;
      d.desired_runid = w.runid;
      d.force_quit = w.force_quit;
      o.cmds.push_back(d);
    }
    o.ncmds = static_cast<int32_t>(o.cmds.size());
    return core_.HandleOrders(o, WallTimeUs());
  }

  /// Polls until `done` or `timeout_us`; true if `done`.
  bool RunUntil(const std::function<bool()>& done, int64_t timeout_us) {
    const int64_t deadline = MonotonicUs() + timeout_us;
    while (!done()) {
      if (MonotonicUs() > deadline) return false;
      core_.Poll(10000);
      Collect();
    }
    return true;
  }
  void RunFor(int64_t us) {
    RunUntil([] { return false; }, us);
  }
  void Collect() {
    while (auto out = core_.TakeOutput(WallTimeUs())) {
      EXPECT_EQ(out->deputy_id, "test-deputy");
      ASSERT_EQ(out->num_commands, static_cast<int16_t>(out->command_ids.size()));
      ASSERT_EQ(out->command_ids.size(), out->text.size());
      std::size_t bytes = 0;
      for (std::size_t i = 0; i < out->text.size(); ++i) {
        output_[out->command_ids[i]] += out->text[i];
        bytes += out->text[i].size();
      }
      max_batch_ = std::max(max_batch_, bytes);
      ++batches_;
    }
  }

  pid_t Pid(const std::string& id) const {
    auto v = core_.Find(id);
    return v ? v->pid : 0;
  }
  bool Running(const std::string& id) const { return Pid(id) != 0; }
  /// Waits until command `id` runs and has printed `text`.
  bool WaitForOutput(const std::string& id, const std::string& text, int64_t timeout_us = 5000000) {
    return RunUntil([&] { return output_[id].find(text) != std::string::npos; }, timeout_us);
  }

  DeputyCore core_;
  std::map<std::string, std::string> output_;
  std::size_t max_batch_ = 0;
  int batches_ = 0;
};

bool ProcessAlive(pid_t pid) {
  ProcStat st;
  return ReadProcStat(pid, &st) && st.state != 'Z';
}

std::vector<pid_t> PidsFromOutput(const std::string& text, const std::string& tag) {
  std::vector<pid_t> pids;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(tag, 0) == 0) pids.push_back(std::stoi(line.substr(tag.size())));
  }
  return pids;
}

TEST(DeputyCore, StartsAndStopsACommand) {
  Harness h;
  EXPECT_TRUE(h.Order({{"sleeper", "sleep 1000", 1}}));
  const pid_t pid = h.Pid("sleeper");
  ASSERT_GT(pid, 0);
  EXPECT_EQ(h.core_.Find("sleeper")->actual_runid, 1);
  ProcStat st;
  // Its own session and group (once the child has run setsid: right after the fork it has not).
  EXPECT_TRUE(h.RunUntil([&] { return ReadProcStat(pid, &st) && st.sid == pid; }, 1000000));
  EXPECT_EQ(st.pgid, pid);
  // The same orders again change nothing.
  EXPECT_FALSE(h.Order({{"sleeper", "sleep 1000", 1}}));
  EXPECT_EQ(h.Pid("sleeper"), pid);
  const int64_t t0 = MonotonicUs();
  h.Order({{"sleeper", "sleep 1000", 1, /*force_quit=*/true}});
  ASSERT_TRUE(h.RunUntil([&] { return !h.Running("sleeper"); }, 3000000));
  EXPECT_LT(MonotonicUs() - t0, 1000000);  // SIGINT ends sleep at once
  const int status = h.core_.Find("sleeper")->exit_code;
  EXPECT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_FALSE(ProcessAlive(pid));
  const auto info = h.core_.Info(123);
  EXPECT_EQ(info.utime, 123);
  EXPECT_EQ(info.deputy_id, "test-deputy");
  ASSERT_EQ(info.ncmds, 1);
  EXPECT_EQ(info.cmds[0].pid, 0);
  EXPECT_EQ(info.cmds[0].exit_code, status);
  EXPECT_EQ(info.cmds[0].cmd.exec_str, "sleep 1000");
  EXPECT_GT(info.phys_mem_total_bytes, 0);
}

TEST(DeputyCore, StopEscalatesToSigkill) {
  Harness h;
  // bash ignores SIGINT, and so does its child (ignored signals survive exec).
  h.Order({{"stubborn", "bash -c 'trap \"\" INT; sleep 1000 & echo ready; wait'", 1, false,
            false, SIGINT, 1.0f}});
  ASSERT_TRUE(h.WaitForOutput("stubborn", "ready"));
  const pid_t pid = h.Pid("stubborn");
  const std::set<pid_t> tree = CommandProcesses(pid, ListProcesses());
  ASSERT_GE(tree.size(), 2u);  // bash and sleep
  const int64_t t0 = MonotonicUs();
  h.Order({{"stubborn", "", 1, true, false, SIGINT, 1.0f}});
  h.RunFor(500000);
  EXPECT_TRUE(h.Running("stubborn"));  // ignored the stop signal
  ASSERT_TRUE(h.RunUntil([&] { return !h.Running("stubborn"); }, 3000000));
  const int64_t took = MonotonicUs() - t0;
  EXPECT_GE(took, 950000);
  EXPECT_LT(took, 2000000);
  const int status = h.core_.Find("stubborn")->exit_code;
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  // SIGKILL went to the whole tree; the kernel may take a moment to finish them off.
  EXPECT_TRUE(h.RunUntil([&] {
    for (pid_t p : tree) {
      if (ProcessAlive(p)) return false;
    }
    return true;
  }, 500000));
}

TEST(DeputyCore, StopReachesTheWholeTree) {
  Harness h;
  // A child in the group, and a grandchild that escaped into its own session.
  h.Order({{"tree",
            "bash -c 'sleep 1001 & echo child $!; setsid bash -c \"echo grandchild \\$\\$; exec "
            "sleep 1002\" & sleep 0.2; wait'",
            1, false, false, SIGTERM, 2.0f}});
  ASSERT_TRUE(h.RunUntil([&] {
    return PidsFromOutput(h.output_["tree"], "child ").size() == 1 &&
           PidsFromOutput(h.output_["tree"], "grandchild ").size() == 1;
  }, 5000000));
  const pid_t child = PidsFromOutput(h.output_["tree"], "child ")[0];
  const pid_t grandchild = PidsFromOutput(h.output_["tree"], "grandchild ")[0];
  ProcStat st;
  ASSERT_TRUE(ReadProcStat(grandchild, &st));
  EXPECT_NE(st.sid, h.Pid("tree"));  // not reachable through the session or group
  EXPECT_TRUE(CommandProcesses(h.Pid("tree"), ListProcesses()).count(grandchild));
  const int64_t t0 = MonotonicUs();
  h.Order({{"tree", "", 1, true, false, SIGTERM, 2.0f}});
  ASSERT_TRUE(h.RunUntil([&] {
    return !h.Running("tree") && !ProcessAlive(child) && !ProcessAlive(grandchild);
  }, 4000000));
  EXPECT_LT(MonotonicUs() - t0, 1500000);  // SIGTERM reached every process: no SIGKILL wait
}

TEST(DeputyCore, OrphansAreKilledWhenTheMainChildExits) {
  Harness h;
  h.Order({{"orphaner", "bash -c 'sleep 1003 & echo orphan $!; setsid sleep 1004 & "
                        "echo orphan $!; sleep 0.6; exit 3'", 1}});
  ASSERT_TRUE(h.RunUntil([&] { return PidsFromOutput(h.output_["orphaner"], "orphan ").size() == 2; },
                         5000000));
  const auto orphans = PidsFromOutput(h.output_["orphaner"], "orphan ");
  for (pid_t p : orphans) EXPECT_TRUE(ProcessAlive(p)) << p;
  ASSERT_TRUE(h.RunUntil([&] { return !h.Running("orphaner"); }, 5000000));
  const int status = h.core_.Find("orphaner")->exit_code;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);
  EXPECT_TRUE(h.RunUntil([&] { return !ProcessAlive(orphans[0]) && !ProcessAlive(orphans[1]); },
                         2000000));
}

TEST(DeputyCore, RespawnBacksOffFrom10msTo1s) {
  Harness h;
  h.Order({{"crasher", "bash -c 'exit 7'", 1, false, /*auto_respawn=*/true}});
  // The delay between the reaping of a run and the next start, as the core saw them.
  std::vector<int64_t> delays;
  int last_starts = h.core_.Find("crasher")->starts;
  h.RunUntil([&] {
    const auto v = h.core_.Find("crasher");
    if (v->starts != last_starts) {
      last_starts = v->starts;
      delays.push_back(v->started_us - v->exited_us);
    }
    return delays.size() >= 9;
  }, 8000000);
  const int64_t expected_ms[] = {10, 20, 40, 80, 160, 320, 640, 1000, 1000};
  ASSERT_EQ(delays.size(), 9u);
  for (std::size_t i = 0; i < delays.size(); ++i) {
    EXPECT_GE(delays[i], expected_ms[i] * 1000) << i;
    EXPECT_LE(delays[i], expected_ms[i] * 1000 + 150000) << i;  // scheduling on a busy host
  }
  EXPECT_EQ(h.core_.Find("crasher")->actual_runid, 1);  // respawns keep the run id
  const int status = h.core_.Find("crasher")->exit_code;
  EXPECT_TRUE(h.core_.Find("crasher")->pid != 0 || (WIFEXITED(status) && WEXITSTATUS(status) == 7));
  // Stopped by order: no more respawns.
  h.Order({{"crasher", "bash -c 'exit 7'", 1, true, true}});
  h.RunUntil([&] { return !h.Running("crasher"); }, 2000000);
  const int starts = h.core_.Find("crasher")->starts;
  h.RunFor(1500000);
  EXPECT_EQ(h.core_.Find("crasher")->starts, starts);
}

TEST(DeputyCore, RestartWithANewRunId) {
  Harness h;
  h.Order({{"s", "sleep 1000", 1}});
  const pid_t first = h.Pid("s");
  ASSERT_GT(first, 0);
  h.Order({{"s", "sleep 1001", 2}});  // new exec takes effect at the next start
  ASSERT_TRUE(h.RunUntil([&] { return h.Pid("s") != 0 && h.Pid("s") != first; }, 3000000));
  EXPECT_EQ(h.core_.Find("s")->actual_runid, 2);
  EXPECT_FALSE(ProcessAlive(first));
  const auto info = h.core_.Info(1);
  EXPECT_EQ(info.cmds[0].cmd.exec_str, "sleep 1001");
  // A completed command is not run again by the same orders.
  h.Order({{"s", "sleep 1001", 2}, {"once", "true", 1}});
  ASSERT_TRUE(h.RunUntil([&] { return !h.Running("once"); }, 3000000));
  EXPECT_FALSE(h.Order({{"s", "sleep 1001", 2}, {"once", "true", 1}}));
  h.RunFor(200000);
  EXPECT_EQ(h.core_.Find("once")->starts, 1);
}

TEST(DeputyCore, CommandsMissingFromOrdersAreStoppedAndRemoved) {
  Harness h;
  h.Order({{"a", "sleep 1000", 1}, {"b", "sleep 1000", 1}});
  const pid_t a = h.Pid("a");
  ASSERT_GT(a, 0);
  h.Order({{"b", "sleep 1000", 1}});  // "a" is not in the orders any more
  ASSERT_TRUE(h.RunUntil([&] { return !h.core_.Find("a").has_value(); }, 3000000));
  EXPECT_FALSE(ProcessAlive(a));
  EXPECT_TRUE(h.Running("b"));
  EXPECT_EQ(h.core_.CommandIds(), std::vector<std::string>{"b"});
}

TEST(DeputyCore, IgnoresStaleOrdersAndOtherDeputies) {
  Harness h;
  EXPECT_FALSE(h.Order({{"a", "sleep 1000", 1}}, WallTimeUs() - 61000000));
  EXPECT_FALSE(h.core_.Find("a").has_value());
  h.RunFor(50000);
  EXPECT_NE(h.output_["a"].find("clocks disagree"), std::string::npos);
  procman_lcm::orders_t other;
  other.utime = WallTimeUs();
  other.deputy_id = "someone-else";
  other.ncmds = 0;
  EXPECT_FALSE(h.core_.HandleOrders(other, WallTimeUs()));
}

TEST(DeputyCore, CapturesOutputInBatches) {
  Harness h;
  h.Order({{"talker", "bash -c 'echo to-stdout; echo to-stderr >&2; head -c 20000 /dev/zero | "
                      "tr \"\\\\0\" x; echo; echo END'", 1},
           {"env", "GREETING=\"hello there\" bash -c 'echo $GREETING from $EVP_PM_CORE_TEST'", 1}});
  ASSERT_TRUE(h.WaitForOutput("talker", "END"));
  ASSERT_TRUE(h.WaitForOutput("env", "from"));
  const std::string& out = h.output_["talker"];
  EXPECT_NE(out.find("to-stdout\n"), std::string::npos);  // no CR/LF translation
  EXPECT_NE(out.find("to-stderr\n"), std::string::npos);
  EXPECT_EQ(std::count(out.begin(), out.end(), 'x'), 20000);
  EXPECT_LE(h.max_batch_, 2u * 4096u);  // flushed past 4096 bytes
  EXPECT_GE(h.batches_, 3);  // 20000 bytes in batches of at most 8 KiB
  EXPECT_NE(h.output_["env"].find("hello there from"), std::string::npos);
}

TEST(DeputyCore, ExpandsVariablesOnTheDeputy) {
  setenv("EVP_PM_CORE_TEST", "deputy-env", 1);
  Harness h;
  h.Order({{"v", "echo ${EVP_PM_CORE_TEST}", 1}});
  ASSERT_TRUE(h.WaitForOutput("v", "deputy-env"));
}

TEST(DeputyCore, ReportsFailuresToStart) {
  Harness h;
  h.Order({{"missing", "evp-no-such-program --flag", 1}, {"badquote", "echo 'open", 1}});
  ASSERT_TRUE(h.RunUntil([&] { return !h.Running("missing"); }, 3000000));
  ASSERT_TRUE(h.WaitForOutput("missing", "cannot execute 'evp-no-such-program'"));
  const int status = h.core_.Find("missing")->exit_code;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 127);
  ASSERT_TRUE(h.WaitForOutput("badquote", "unterminated single quote"));
  EXPECT_EQ(WEXITSTATUS(h.core_.Find("badquote")->exit_code), 127);
  EXPECT_FALSE(h.Running("badquote"));
}

TEST(DeputyCore, MeasuresCpuAndMemory) {
  Harness h;
  h.Order({{"busy", "bash -c 'while :; do :; done'", 1}, {"idle", "sleep 1000", 1}});
  h.RunFor(2300000);
  const auto info = h.core_.Info(1);
  ASSERT_EQ(info.ncmds, 2);
  EXPECT_EQ(info.cmds[0].cmd.command_id, "busy");
  // Busy looping on a loaded 2-core machine still gets a good share; sleeping gets none.
  EXPECT_GT(info.cmds[0].cpu_usage, 0.02f);
  EXPECT_LT(info.cmds[1].cpu_usage, 0.01f);
  EXPECT_LE(info.cmds[0].cpu_usage, 1.0f);
  EXPECT_GT(info.cmds[0].mem_rss_bytes, 100 * 1024);
  EXPECT_GT(info.cmds[0].mem_vsize_bytes, info.cmds[0].mem_rss_bytes);
  EXPECT_GE(info.cpu_load, 0.f);
  EXPECT_LE(info.cpu_load, 1.f);
}

TEST(DeputyCore, StopAllKillsWithinTheGivenTime) {
  Harness h;
  h.Order({{"a", "sleep 1000", 1},
           {"b", "bash -c 'trap \"\" INT TERM; echo ready; while :; do sleep 1; done'", 1}});
  ASSERT_TRUE(h.WaitForOutput("b", "ready"));
  const int64_t t0 = MonotonicUs();
  EXPECT_TRUE(h.core_.StopAll(1000000));
  ASSERT_TRUE(h.RunUntil([&] { return h.core_.AllStopped(); }, 3000000));
  EXPECT_LT(MonotonicUs() - t0, 1800000);
  // Nothing starts again.
  h.Order({{"a", "sleep 1000", 1, true}, {"b", "sleep 1", 1, true}});
  h.RunFor(100000);
  EXPECT_TRUE(h.core_.AllStopped());
}

}  // namespace
}  // namespace evp::procman
