#include "evp/procman/sheriff_core.h"

#include <gtest/gtest.h>

#include "evp/common/time.h"

namespace evp::procman {
namespace {

const char* kConfig = R"(
group "drone" {
  cmd "camera" { deputy = "drone"; exec = "cam"; auto_respawn = "true"; }
  cmd "flight" { deputy = "drone"; exec = "fly"; stop_signal = 15; stop_time_allowed = 4; }
}
group "base" { cmd "slam" { deputy = "base"; exec = "slam"; } }
cmd "local" { exec = "true"; }
script "up" { start group "drone" wait "running"; start cmd "slam"; wait ms 50; }
script "all" { run_script "up"; stop everything wait "stopped"; }
)";

/// A deputy's report built from what the sheriff's orders asked for (an ideal deputy).
procman_lcm::deputy_info_t Report(const std::string& deputy,
                                  const std::vector<procman_lcm::orders_t>& orders,
                                  int64_t utime, int32_t pid_base = 100) {
  procman_lcm::deputy_info_t info;
  info.utime = utime;
  info.deputy_id = deputy;
  for (const auto& o : orders) {
    if (o.deputy_id != deputy) continue;
    int32_t pid = pid_base;
    for (const auto& d : o.cmds) {
      procman_lcm::cmd_status_t s;
      s.cmd = d.cmd;
      s.pid = d.force_quit ? 0 : pid++;
      s.actual_runid = d.desired_runid;
      s.exit_code = d.force_quit ? 2 : 0;  // stopped by SIGINT
      info.cmds.push_back(s);
    }
  }
  info.ncmds = static_cast<int32_t>(info.cmds.size());
  return info;
}

procman_lcm::deputy_info_t Empty(const std::string& deputy, int64_t utime) {
  return Report(deputy, {}, utime);
}

TEST(SheriffCore, OrdersOnlyToDeputiesHeardFrom) {
  const Config config = ParseConfig(kConfig);
  SheriffCore core(config, "laptop", "me", false);
  EXPECT_TRUE(core.MakeOrders(1).empty());
  const int64_t now = WallTimeUs();
  EXPECT_FALSE(core.HandleInfo(Empty("drone", now - 31000000), now));  // too old
  EXPECT_TRUE(core.MakeOrders(now).empty());
  core.HandleInfo(Empty("drone", now), now);
  EXPECT_TRUE(core.dirty());
  auto orders = core.MakeOrders(now);
  ASSERT_EQ(orders.size(), 1u);
  EXPECT_EQ(orders[0].deputy_id, "drone");
  EXPECT_EQ(orders[0].sheriff_id, "me");
  EXPECT_EQ(orders[0].utime, now);
  ASSERT_EQ(orders[0].ncmds, 2);
  const auto& flight = orders[0].cmds[1];
  EXPECT_EQ(flight.cmd.command_id, "flight");
  EXPECT_EQ(flight.cmd.exec_str, "fly");
  EXPECT_EQ(flight.cmd.group, "drone");
  EXPECT_EQ(flight.cmd.stop_signal, 15);
  EXPECT_FLOAT_EQ(flight.cmd.stop_time_allowed, 4.f);
  EXPECT_EQ(flight.desired_runid, 0);
  EXPECT_FALSE(flight.force_quit);
  EXPECT_TRUE(orders[0].cmds[0].cmd.auto_respawn);
  // A command without deputy goes to the sheriff's host.
  core.HandleInfo(Empty("laptop", now), now);
  orders = core.MakeOrders(now);
  ASSERT_EQ(orders.size(), 2u);
  EXPECT_EQ(orders[1].deputy_id, "laptop");
  ASSERT_EQ(orders[1].ncmds, 1);
  EXPECT_EQ(orders[1].cmds[0].cmd.command_id, "local");
}

TEST(SheriffCore, ScriptRunsWithWaits) {
  const Config config = ParseConfig(kConfig);
  SheriffCore core(config, "laptop", "me", false);
  ScriptRunner script(config, "all");
  const int64_t now = WallTimeUs();
  int64_t t = 0;
  EXPECT_FALSE(script.Step(&core, t));
  // The drone group was started and waits for the deputy.
  for (const SheriffCommand* c : core.Match(ScriptAction::Target::kGroup, "drone")) {
    EXPECT_EQ(c->Status(), kStatusStarting);
    EXPECT_EQ(c->state.desired_runid, 1);
  }
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "slam")[0]->state.desired_runid, 0);
  t += 200000;
  EXPECT_FALSE(script.Step(&core, t));
  core.HandleInfo(Empty("drone", now), now);
  core.HandleInfo(Report("drone", core.MakeOrders(now), now), now);
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "camera")[0]->Status(), kStatusRunning);
  // Met: the next action comes at least 100 ms after the waiting one (applied at 0): now.
  EXPECT_FALSE(script.Step(&core, t));
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "slam")[0]->state.desired_runid, 1);
  // wait ms 50
  EXPECT_FALSE(script.Step(&core, t + 49000));
  EXPECT_FALSE(script.Step(&core, t + 50000));  // stop everything: waits for stopped
  for (const SheriffCommand& c : core.commands()) EXPECT_TRUE(c.state.force_quit) << c.spec.id;
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "camera")[0]->Status(), kStatusStopping);
  core.HandleInfo(Report("drone", core.MakeOrders(now), now), now);
  EXPECT_TRUE(script.Step(&core, t + 60000));  // slam/local never ran: already stopped
  EXPECT_TRUE(script.finished());
}

TEST(SheriffCore, GapAfterWait) {
  const Config config = ParseConfig(
      "cmd \"a\" { deputy = \"d\"; exec = \"x\"; }\n"
      "cmd \"b\" { deputy = \"d\"; exec = \"y\"; }\n"
      "script \"s\" { stop cmd \"a\" wait \"stopped\"; start cmd \"b\"; }");
  SheriffCore core(config, "h", "me", false);
  ScriptRunner script(config, "s");
  // "a" is already stopped: the wait is met at once, but "start b" waits 100 ms.
  EXPECT_FALSE(script.Step(&core, 1000000));
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "b")[0]->state.desired_runid, 0);
  EXPECT_FALSE(script.Step(&core, 1099000));
  EXPECT_TRUE(script.Step(&core, 1100000));
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "b")[0]->state.desired_runid, 1);
}

TEST(SheriffCore, AdoptsWhatDeputiesRun) {
  const Config config = ParseConfig(kConfig);
  SheriffCore core(config, "laptop", "me", false);
  const int64_t now = WallTimeUs();
  procman_lcm::deputy_info_t info = Empty("drone", now);
  procman_lcm::cmd_status_t s;
  s.cmd.command_id = "camera";
  s.pid = 4242;
  s.actual_runid = 9;
  info.cmds.push_back(s);
  info.ncmds = 1;
  EXPECT_TRUE(core.HandleInfo(info, now));
  const SheriffCommand* cam = core.Match(ScriptAction::Target::kCmd, "camera")[0];
  EXPECT_EQ(cam->state.desired_runid, 9);
  EXPECT_EQ(cam->Status(), kStatusRunning);
  auto orders = core.MakeOrders(now);
  ASSERT_EQ(orders.size(), 1u);
  EXPECT_EQ(orders[0].cmds[0].desired_runid, 9);  // keeps it running, no restart
  core.Apply(ScriptAction::Kind::kStart, ScriptAction::Target::kCmd, "camera");
  EXPECT_EQ(cam->state.desired_runid, 9);  // start of a running command changes nothing
}

TEST(SheriffCore, SecondSheriffAndObserver) {
  const Config config = ParseConfig(kConfig);
  SheriffCore core(config, "laptop", "me", false);
  procman_lcm::orders_t mine;
  mine.sheriff_id = "me";
  EXPECT_FALSE(core.HandleOrders(mine).has_value());
  procman_lcm::orders_t other;
  other.sheriff_id = "other:1:2";
  other.deputy_id = "drone";
  procman_lcm::cmd_desired_t d;
  d.cmd.command_id = "flight";
  d.desired_runid = 5;
  d.force_quit = false;
  other.cmds.push_back(d);
  other.ncmds = 1;
  EXPECT_EQ(core.HandleOrders(other).value_or(""), "other:1:2");
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "flight")[0]->state.desired_runid, 0);
  core.BecomeObserver();
  core.HandleOrders(other);  // observers show the other sheriff's wishes
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "flight")[0]->state.desired_runid, 5);
  const int64_t now = WallTimeUs();
  core.HandleInfo(Empty("drone", now), now);
  EXPECT_TRUE(core.MakeOrders(now).empty());
}

TEST(SheriffCore, LastOutputLineAndNames) {
  const Config config = ParseConfig(kConfig);
  SheriffCore core(config, "laptop", "me", false);
  procman_lcm::output_t out;
  out.deputy_id = "drone";
  out.command_ids = {"camera", "flight"};
  out.text = {"first\nsecond\n\n", "progress 10%\rprogress 20%"};
  out.num_commands = 2;
  core.HandleOutput(out);
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "camera")[0]->last_output_line, "second");
  EXPECT_EQ(core.Match(ScriptAction::Target::kCmd, "flight")[0]->last_output_line, "progress 20%");
  ScriptAction::Target target;
  ASSERT_TRUE(core.ResolveName("slam", &target));
  EXPECT_EQ(target, ScriptAction::Target::kCmd);
  ASSERT_TRUE(core.ResolveName("drone", &target));
  EXPECT_EQ(target, ScriptAction::Target::kGroup);
  ASSERT_TRUE(core.ResolveName("everything", &target));
  EXPECT_EQ(target, ScriptAction::Target::kEverything);
  EXPECT_FALSE(core.ResolveName("nothing", &target));
  EXPECT_EQ(core.Apply(ScriptAction::Kind::kRestart, ScriptAction::Target::kGroup, "drone"), 2);
  EXPECT_THROW(ScriptRunner(config, "absent"), ConfigError);
}

}  // namespace
}  // namespace evp::procman
