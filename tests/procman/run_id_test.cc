#include "evp/procman/run_id.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <climits>
#include <csignal>

namespace evp::procman {
namespace {

struct OrderCase {
  bool running;
  int32_t actual, desired;
  bool force_quit;
  OrderAction action;
  int32_t actual_after;
};

TEST(RunIdRules, DeputyDecision) {
  const OrderCase cases[] = {
      // stopped, new run id, should run -> start with the new id
      {false, 0, 1, false, OrderAction::kStart, 1},
      {false, 3, 4, false, OrderAction::kStart, 4},
      {false, 5, 0, false, OrderAction::kStart, 0},  // a sheriff restarted from zero
      // stopped, same run id: nothing (a completed command is not run again)
      {false, 2, 2, false, OrderAction::kNone, 2},
      // stopped, force_quit: nothing, but the run id is taken
      {false, 1, 2, true, OrderAction::kNone, 2},
      {false, 1, 0, true, OrderAction::kNone, 1},
      // running, force_quit -> stop
      {true, 2, 2, true, OrderAction::kStop, 2},
      // running, a new run id -> stop (the restart starts after the exit)
      {true, 2, 3, false, OrderAction::kStop, 2},
      // running, desired 0 (a sheriff that does not know it yet) -> keep running
      {true, 2, 0, false, OrderAction::kNone, 2},
      // running, same run id -> nothing
      {true, 2, 2, false, OrderAction::kNone, 2},
  };
  for (const OrderCase& c : cases) {
    SCOPED_TRACE(testing::Message() << c.running << " " << c.actual << " " << c.desired << " "
                                    << c.force_quit);
    const OrderDecision d = DecideOrder(c.running, c.actual, c.desired, c.force_quit);
    EXPECT_EQ(d.action, c.action);
    EXPECT_EQ(d.actual_runid, c.actual_after);
  }
}

TEST(RunIdRules, RunIdsWrapToOne) {
  EXPECT_EQ(NextRunId(0), 1);
  EXPECT_EQ(NextRunId(41), 42);
  EXPECT_EQ(NextRunId(INT32_MAX - 1), INT32_MAX);
  EXPECT_EQ(NextRunId(INT32_MAX), 1);
}

TEST(RunIdRules, SheriffStartStopRestart) {
  SheriffCmdState s;
  SheriffStart(&s);
  EXPECT_EQ(s.desired_runid, 1);
  SheriffStart(&s);  // already sent: no second increment
  EXPECT_EQ(s.desired_runid, 1);
  s.actual_runid = 1;
  s.pid = 100;  // running
  SheriffStart(&s);
  EXPECT_EQ(s.desired_runid, 1);
  SheriffRestart(&s);
  EXPECT_EQ(s.desired_runid, 2);
  SheriffStop(&s);
  EXPECT_TRUE(s.force_quit);
  EXPECT_EQ(s.desired_runid, 2);
  s.pid = 0;
  s.actual_runid = 2;
  SheriffStart(&s);  // stopped: a new run
  EXPECT_EQ(s.desired_runid, 3);
  EXPECT_FALSE(s.force_quit);
  s.desired_runid = INT32_MAX;
  s.actual_runid = INT32_MAX;
  SheriffRestart(&s);
  EXPECT_EQ(s.desired_runid, 1);
}

TEST(RunIdRules, SheriffAdoptsRunningCommands) {
  SheriffCmdState s;  // a freshly loaded config: desired 0
  SheriffApplyReport(&s, 1234, 7, 0, false);
  EXPECT_EQ(s.desired_runid, 7);
  EXPECT_FALSE(s.force_quit);
  EXPECT_EQ(StatusString(s), kStatusRunning);
  // A stopped command with a run id is adopted as completed: not started again.
  SheriffCmdState t;
  SheriffApplyReport(&t, 0, 3, 0, false);
  EXPECT_EQ(t.desired_runid, 3);
  EXPECT_TRUE(t.force_quit);
  // Nothing to adopt.
  SheriffCmdState u;
  SheriffApplyReport(&u, 0, 0, 0, false);
  EXPECT_EQ(u.desired_runid, 0);
  EXPECT_FALSE(u.force_quit);
}

TEST(RunIdRules, CompletedCommandGetsForceQuit) {
  SheriffCmdState s;
  SheriffStart(&s);
  SheriffApplyReport(&s, 0, 0, 0, false);  // old report: not yet started
  EXPECT_FALSE(s.force_quit);
  SheriffApplyReport(&s, 55, 1, 0, false);
  EXPECT_FALSE(s.force_quit);
  SheriffApplyReport(&s, 0, 1, 0, false);  // ran to completion
  EXPECT_TRUE(s.force_quit);
  // With auto_respawn the deputy restarts it: no force_quit.
  SheriffCmdState r;
  SheriffStart(&r);
  SheriffApplyReport(&r, 0, 1, 256, true);
  EXPECT_FALSE(r.force_quit);
}

TEST(RunIdRules, StatusStrings) {
  SheriffCmdState s;
  EXPECT_EQ(StatusString(s), kStatusStoppedOk);  // never run
  s.desired_runid = 1;
  EXPECT_EQ(StatusString(s), kStatusStarting);
  s.actual_runid = 1;
  s.pid = 10;
  EXPECT_EQ(StatusString(s), kStatusRunning);
  s.desired_runid = 2;
  EXPECT_EQ(StatusString(s), kStatusRestarting);
  s.desired_runid = 1;
  s.force_quit = true;
  EXPECT_EQ(StatusString(s), kStatusStopping);
  s.pid = 0;
  s.exit_code = SIGINT;  // raw status: killed by SIGINT
  ASSERT_TRUE(WIFSIGNALED(s.exit_code));
  EXPECT_EQ(StatusString(s), kStatusStoppedOk);
  s.exit_code = SIGKILL;
  EXPECT_EQ(StatusString(s), kStatusStoppedOk);
  s.exit_code = SIGSEGV;
  EXPECT_EQ(StatusString(s), kStatusStoppedError);
  s.exit_code = 1 << 8;  // exit(1)
  EXPECT_EQ(StatusString(s), kStatusStoppedError);
  s.exit_code = 0;
  EXPECT_EQ(StatusString(s), kStatusStoppedOk);
  s.force_quit = false;
  s.exit_code = SIGTERM;  // killed by someone else, not us
  EXPECT_EQ(StatusString(s), kStatusStoppedError);
  s.removing = true;
  EXPECT_EQ(StatusString(s), kStatusRemoving);
  s.pid = 3;
  EXPECT_EQ(StatusString(s), kStatusStopping);
  EXPECT_TRUE(IsStoppedStatus(kStatusStoppedOk));
  EXPECT_TRUE(IsStoppedStatus(kStatusStoppedError));
  EXPECT_FALSE(IsStoppedStatus(kStatusStopping));
}

}  // namespace
}  // namespace evp::procman
