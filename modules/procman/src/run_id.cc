#include "evp/procman/run_id.h"

#include <sys/wait.h>

#include <csignal>
#include <limits>

namespace evp::procman {

OrderDecision DecideOrder(bool running, int32_t actual, int32_t desired, bool force_quit) {
  const bool should_be_running = !force_quit;
  OrderDecision d;
  d.actual_runid = actual;
  if (!running && actual != desired && should_be_running) {
    d.action = OrderAction::kStart;
    d.actual_runid = desired;
  } else if (running && (!should_be_running || (desired != actual && desired != 0))) {
    d.action = OrderAction::kStop;
  } else if (desired != 0) {
    d.actual_runid = desired;
  }
  return d;
}

int32_t NextRunId(int32_t id) {
  return id >= std::numeric_limits<int32_t>::max() || id < 0 ? 1 : id + 1;
}

void SheriffStart(SheriffCmdState* s) {
  const bool running = s->pid != 0 && !s->force_quit;
  const bool start_pending = !s->force_quit && s->desired_runid != s->actual_runid;
  if (!running && !start_pending) s->desired_runid = NextRunId(s->desired_runid);
  s->force_quit = false;
}

void SheriffRestart(SheriffCmdState* s) {
  s->desired_runid = NextRunId(s->desired_runid);
  s->force_quit = false;
}

void SheriffStop(SheriffCmdState* s) { s->force_quit = true; }

void SheriffApplyReport(SheriffCmdState* s, int32_t pid, int32_t actual_runid, int32_t exit_code,
                        bool auto_respawn) {
  s->reported = true;
  s->pid = pid;
  s->actual_runid = actual_runid;
  s->exit_code = exit_code;
  if (s->desired_runid == 0 && actual_runid != 0) {
    s->desired_runid = actual_runid;
    if (pid == 0) s->force_quit = true;
    return;
  }
  if (pid == 0 && !auto_respawn && !s->force_quit && s->desired_runid != 0 &&
      s->desired_runid == actual_runid) {
    s->force_quit = true;
  }
}

std::string StatusString(const SheriffCmdState& s) {
  if (s.desired_runid != s.actual_runid && !s.force_quit && !s.removing) {
    return s.pid == 0 ? kStatusStarting : kStatusRestarting;
  }
  if (s.pid != 0) {
    return (s.force_quit || s.removing) ? kStatusStopping : kStatusRunning;
  }
  if (s.removing) return kStatusRemoving;
  if (s.exit_code == 0) return kStatusStoppedOk;
  if (s.force_quit && WIFSIGNALED(s.exit_code)) {
    const int sig = WTERMSIG(s.exit_code);
    if (sig == SIGINT || sig == SIGTERM || sig == SIGKILL) return kStatusStoppedOk;
  }
  return kStatusStoppedError;
}

bool IsStoppedStatus(const std::string& status) {
  return status == kStatusStoppedOk || status == kStatusStoppedError;
}

}  // namespace evp::procman
