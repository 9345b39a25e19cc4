#include "evp/procman/deputy_core.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>
#include <tuple>

#include "evp/common/options.h"
#include "evp/common/time.h"
#include "evp/procman/exec_split.h"
#include "evp/procman/run_id.h"

namespace evp::procman {

namespace {

int g_sigchld_pipe[2] = {-1, -1};

void OnSigchld(int) {
  const int saved = errno;
  const char c = 'c';
  [[maybe_unused]] ssize_t r = write(g_sigchld_pipe[1], &c, 1);
  errno = saved;
}

void InstallSigchldHandler() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (pipe2(g_sigchld_pipe, O_NONBLOCK | O_CLOEXEC) != 0) std::abort();
    struct sigaction sa {};
    sa.sa_handler = OnSigchld;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART | SA_NOCLDSTOP;
    sigaction(SIGCHLD, &sa, nullptr);
  });
}

void DrainSigchldPipe() {
  char buf[256];
  while (read(g_sigchld_pipe[0], buf, sizeof(buf)) > 0) {
  }
}

bool Alive(pid_t pid) {
  ProcStat st;
  return ReadProcStat(pid, &st) && st.state != 'Z' && st.state != 'X';
}

// What Info reports for one command, to detect changes.
using Signature = std::tuple<std::string, std::string, bool, int, float, pid_t, int32_t, int32_t>;

}  // namespace

DeputyCore::DeputyCore(DeputyCoreOptions options) : options_(std::move(options)) {
  InstallSigchldHandler();
  host_stats_ = host_.Sample();
}

DeputyCore::~DeputyCore() {
  const auto procs = ListProcesses();
  for (auto& [id, c] : commands_) {
    if (c.pid > 0) {
      std::set<pid_t> all = CommandProcesses(c.pid, procs);
      all.insert(c.members.begin(), c.members.end());
      SignalAll(all, SIGKILL);
      int status = 0;
      waitpid(c.pid, &status, 0);
      for (pid_t p : all) waitpid(p, &status, WNOHANG);
    }
    CloseOutput(&c);
  }
}

std::optional<DeputyCore::CommandView> DeputyCore::Find(const std::string& id) const {
  auto it = commands_.find(id);
  if (it == commands_.end()) return std::nullopt;
  CommandView v;
  v.id = id;
  v.pid = it->second.pid;
  v.actual_runid = it->second.actual_runid;
  v.exit_code = it->second.exit_code;
  v.starts = it->second.starts;
  v.started_us = it->second.started_us;
  v.exited_us = it->second.exited_us;
  return v;
}

std::vector<std::string> DeputyCore::CommandIds() const {
  std::vector<std::string> ids;
  for (const auto& kv : commands_) ids.push_back(kv.first);
  return ids;
}

bool DeputyCore::HandleOrders(const procman_lcm::orders_t& orders, int64_t now_wall_us) {
  if (orders.deputy_id != options_.deputy_id) return false;
  if (now_wall_us - orders.utime > options_.max_orders_age_us) {
    const int64_t now = MonotonicUs();
    if (last_stale_warning_us_ != 0 && now - last_stale_warning_us_ < 10000000) return false;
    last_stale_warning_us_ = now;  // say it every 10 s, not with every order
    const std::string text = "[evp-deputy] ignoring orders from sheriff " + orders.sheriff_id +
                             " that are " +
                             std::to_string((now_wall_us - orders.utime) / 1000000) +
                             " s old: the sheriff's and deputy's clocks disagree\n";
    for (const auto& d : orders.cmds) AddMessage(d.cmd.command_id, text);
    if (orders.cmds.empty()) AddMessage("", text);
    return false;
  }
  auto signature = [this] {
    std::vector<Signature> sig;
    for (const auto& [id, c] : commands_) {
      sig.emplace_back(id, c.cmd.exec_str + '\n' + c.cmd.group, c.cmd.auto_respawn,
                       c.cmd.stop_signal, c.cmd.stop_time_allowed, c.pid, c.actual_runid,
                       c.exit_code);
    }
    return sig;
  };
  const auto before = signature();
  std::set<std::string> named;
  for (const procman_lcm::cmd_desired_t& d : orders.cmds) {
    if (d.cmd.command_id.empty() || !named.insert(d.cmd.command_id).second) continue;
    Command& c = commands_[d.cmd.command_id];
    c.cmd = d.cmd;
    c.desired_runid = d.desired_runid;
    c.force_quit = d.force_quit;
    c.in_orders = true;
    Decide(&c);
  }
  for (auto it = commands_.begin(); it != commands_.end();) {
    Command& c = it->second;
    if (named.count(it->first)) {
      ++it;
      continue;
    }
    c.in_orders = false;
    c.force_quit = true;
    c.respawn_at_us = 0;
    if (c.pid == 0) {
      CloseOutput(&c);
      it = commands_.erase(it);
      continue;
    }
    if (!c.stopping) Stop(&c, SecondsToUs(std::max(0.f, c.cmd.stop_time_allowed)));
    ++it;
  }
  return signature() != before;
}

bool DeputyCore::Decide(Command* c) {
  const OrderDecision d = DecideOrder(c->pid != 0, c->actual_runid, c->desired_runid,
                                      c->force_quit || !c->in_orders);
  if (c->force_quit) c->respawn_at_us = 0;
  switch (d.action) {
    case OrderAction::kStart:
      c->actual_runid = d.actual_runid;
      c->respawn_at_us = 0;
      c->respawn_delay_us = options_.respawn_min_us;
      return Start(c);
    case OrderAction::kStop:
      c->respawn_at_us = 0;
      if (!c->stopping) Stop(c, SecondsToUs(std::max(0.f, c->cmd.stop_time_allowed)));
      return true;
    case OrderAction::kNone:
      if (c->actual_runid != d.actual_runid) {
        c->actual_runid = d.actual_runid;
        return true;
      }
      return false;
  }
  return false;
}

bool DeputyCore::Start(Command* c) {
  ExecLine line;
  try {
    line = SplitExec(c->cmd.exec_str);
  } catch (const ConfigError& e) {
    AddMessage(c->cmd.command_id, std::string("[evp-deputy] cannot start: ") + e.what() + "\n");
    c->exit_code = 127 << 8;  // as if it had exited with 127
    return true;
  }
  CloseOutput(c);  // a previous run's terminal, if its orphans were still being reaped
  SpawnedChild child;
  std::string error;
  if (!SpawnInPty(line, &child, &error)) {
    AddMessage(c->cmd.command_id, "[evp-deputy] cannot start: " + error + "\n");
    c->exit_code = 127 << 8;
    return true;
  }
  c->pid = child.pid;
  c->pty_fd = child.pty_fd;
  c->exit_code = 0;
  c->stopping = false;
  c->kill_at_us = 0;
  c->started_us = MonotonicUs();
  c->starts += 1;
  c->members = {child.pid};
  c->last_ticks = 0;
  c->last_sample_us = 0;
  c->cpu_usage = 0;
  c->vsize_bytes = 0;
  c->rss_bytes = 0;
  return true;
}

void DeputyCore::Stop(Command* c, int64_t kill_after_us) {
  if (c->pid == 0) return;
  std::set<pid_t> tree = CommandProcesses(c->pid, ListProcesses());
  c->members.insert(tree.begin(), tree.end());
  const int sig = c->cmd.stop_signal >= 1 ? c->cmd.stop_signal : SIGINT;
  // The main child first, then its tree (a process group signal would miss descendants that
  // moved to their own group).
  kill(c->pid, sig);
  tree.erase(c->pid);
  SignalAll(tree, sig);
  c->stopping = true;
  c->kill_at_us = MonotonicUs() + kill_after_us;
}

bool DeputyCore::StopAll(int64_t kill_after_us) {
  bool any = false;
  const int64_t now = MonotonicUs();
  for (auto& [id, c] : commands_) {
    c.force_quit = true;
    c.respawn_at_us = 0;
    if (c.pid == 0) continue;
    any = true;
    const int64_t after =
        kill_after_us >= 0 ? kill_after_us : SecondsToUs(std::max(0.f, c.cmd.stop_time_allowed));
    if (!c.stopping) {
      Stop(&c, after);
    } else {
      c.kill_at_us = std::min(c.kill_at_us, now + after);
    }
  }
  return any;
}

bool DeputyCore::AllStopped() const {
  for (const auto& [id, c] : commands_) {
    if (c.pid != 0 || !c.orphans.empty()) return false;
  }
  return true;
}

void DeputyCore::AddMessage(const std::string& command_id, const std::string& text) {
  if (pending_bytes_ == 0) first_pending_us_ = MonotonicUs();
  pending_output_[command_id] += text;
  pending_bytes_ += text.size();
}

void DeputyCore::ReadOutput(Command* c, bool drain) {
  if (c->pty_fd < 0) return;
  char buf[4096];
  while (true) {
    const ssize_t n = read(c->pty_fd, buf, sizeof(buf));
    if (n > 0) {
      std::replace(buf, buf + n, '\0', '?');  // LCM strings end at NUL
      AddMessage(c->cmd.command_id, std::string(buf, static_cast<std::size_t>(n)));
      if (!drain && pending_bytes_ >= static_cast<std::size_t>(options_.output_flush_bytes)) {
        return;  // let the caller flush before reading more
      }
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
    CloseOutput(c);  // EOF or EIO: no process holds the terminal any more
    return;
  }
}

void DeputyCore::CloseOutput(Command* c) {
  if (c->pty_fd >= 0) close(c->pty_fd);
  c->pty_fd = -1;
}

bool DeputyCore::Reap() {
  bool changed = false;
  const int64_t now = MonotonicUs();
  for (auto it = commands_.begin(); it != commands_.end();) {
    Command& c = it->second;
    if (c.pid <= 0) {
      ++it;
      continue;
    }
    int status = 0;
    const pid_t r = waitpid(c.pid, &status, WNOHANG);
    if (r == 0 || (r < 0 && errno == EINTR)) {
      ++it;
      continue;
    }
    if (r < 0) status = 0;  // not our child any more (should not happen)
    changed = true;
    // Orphans: whatever is left of its tree (same session or group, or known descendants).
    std::set<pid_t> left = CommandProcesses(c.pid, ListProcesses());
    left.insert(c.members.begin(), c.members.end());
    left.erase(c.pid);
    for (pid_t p : left) {
      if (Alive(p)) {
        kill(p, SIGKILL);
        c.orphans.insert(p);
      }
    }
    ReadOutput(&c, /*drain=*/true);
    if (c.orphans.empty()) CloseOutput(&c);
    const bool was_stopping = c.stopping;
    const int64_t ran_us = now - c.started_us;
    c.exited_us = now;
    c.pid = 0;
    c.exit_code = status;
    c.stopping = false;
    c.kill_at_us = 0;
    c.members.clear();
    c.cpu_usage = 0;
    c.vsize_bytes = 0;
    c.rss_bytes = 0;
    if (!c.in_orders) {
      if (c.orphans.empty()) {
        CloseOutput(&c);
        it = commands_.erase(it);
        continue;
      }
    } else if (was_stopping) {
      Decide(&c);  // a restart starts the new run now
    } else if (c.cmd.auto_respawn && !c.force_quit) {
      if (ran_us >= options_.respawn_reset_run_us) c.respawn_delay_us = options_.respawn_min_us;
      if (c.respawn_delay_us <= 0) c.respawn_delay_us = options_.respawn_min_us;
      c.respawn_at_us = now + c.respawn_delay_us;
      c.respawn_delay_us = std::min(2 * c.respawn_delay_us, options_.respawn_max_us);
    }
    ++it;
  }
  ReapOrphans();
  if (options_.reap_strays) ReapStrays();
  return changed;
}

void DeputyCore::ReapStrays() {
  // As a child subreaper the deputy inherits orphans it never started (or already forgot):
  // reap those, and leave the commands' own children to Reap().
  while (true) {
    siginfo_t info{};
    if (waitid(P_ALL, 0, &info, WEXITED | WNOHANG | WNOWAIT) != 0 || info.si_pid == 0) return;
    for (const auto& [id, c] : commands_) {
      if (c.pid == info.si_pid) return;
    }
    int status = 0;
    waitpid(info.si_pid, &status, WNOHANG);
  }
}

void DeputyCore::ReapOrphans() {
  for (auto it = commands_.begin(); it != commands_.end();) {
    Command& c = it->second;
    for (auto o = c.orphans.begin(); o != c.orphans.end();) {
      int status = 0;
      const pid_t r = waitpid(*o, &status, WNOHANG);
      if (r == *o || (r < 0 && errno == ECHILD && !Alive(*o))) {
        o = c.orphans.erase(o);
      } else {
        ++o;
      }
    }
    if (c.orphans.empty() && c.pid == 0) {
      ReadOutput(&c, /*drain=*/true);
      CloseOutput(&c);
      if (!c.in_orders) {
        it = commands_.erase(it);
        continue;
      }
    }
    ++it;
  }
}

bool DeputyCore::RunTimers() {
  bool changed = false;
  const int64_t now = MonotonicUs();
  for (auto& [id, c] : commands_) {
    if (c.pid > 0 && c.stopping && c.kill_at_us != 0 && now >= c.kill_at_us) {
      std::set<pid_t> tree = CommandProcesses(c.pid, ListProcesses());
      tree.insert(c.members.begin(), c.members.end());
      SignalAll(tree, SIGKILL);
      c.kill_at_us = now + 1000000;  // again in 1 s if something survived
    }
    if (c.pid == 0 && c.respawn_at_us != 0 && now >= c.respawn_at_us) {
      c.respawn_at_us = 0;
      if (c.in_orders && !c.force_quit) changed = Start(&c) || changed;
    }
  }
  if (now - last_sample_us_ >= options_.sample_period_us) {
    Sample();
  } else if (now - last_tree_scan_us_ >= options_.tree_scan_period_us) {
    bool any_running = false;
    for (const auto& [id, c] : commands_) any_running = any_running || c.pid > 0;
    if (any_running) UpdateTrees(ListProcesses());
  }
  return changed;
}

void DeputyCore::UpdateTrees(const std::vector<ProcStat>& procs) {
  last_tree_scan_us_ = MonotonicUs();
  std::set<pid_t> alive;
  for (const ProcStat& p : procs) {
    if (p.state != 'Z') alive.insert(p.pid);
  }
  for (auto& [id, c] : commands_) {
    if (c.pid == 0) continue;
    std::set<pid_t> tree = CommandProcesses(c.pid, procs);
    // Keep known members that are still alive: a descendant that left the session keeps its
    // place even after its parent exits and it is re-parented.
    for (pid_t m : c.members) {
      if (alive.count(m)) tree.insert(m);
    }
    c.members = std::move(tree);
  }
}

void DeputyCore::Sample() {
  const int64_t now = MonotonicUs();
  last_sample_us_ = now;
  host_stats_ = host_.Sample();
  const auto procs = ListProcesses();
  std::map<pid_t, const ProcStat*> by_pid;
  for (const ProcStat& p : procs) by_pid[p.pid] = &p;
  UpdateTrees(procs);
  for (auto& [id, c] : commands_) {
    if (c.pid == 0) continue;
    uint64_t ticks = 0;
    int64_t vsize = 0, rss = 0;
    for (pid_t p : c.members) {
      auto it = by_pid.find(p);
      if (it == by_pid.end() || it->second->state == 'Z') continue;
      ticks += it->second->cpu_ticks;
      vsize += it->second->vsize_bytes;
      rss += it->second->rss_bytes;
    }
    if (c.last_sample_us != 0 && now > c.last_sample_us && ticks >= c.last_ticks) {
      const double cpu_s = static_cast<double>(ticks - c.last_ticks) / TicksPerSecond();
      const double wall_s = UsToSeconds(now - c.last_sample_us) * NumCpus();
      c.cpu_usage = static_cast<float>(std::clamp(cpu_s / wall_s, 0.0, 1.0));
    }
    c.last_ticks = ticks;
    c.last_sample_us = now;
    c.vsize_bytes = vsize;
    c.rss_bytes = rss;
  }
}

int64_t DeputyCore::TimeToNextTimerUs(int64_t cap_us) const {
  const int64_t now = MonotonicUs();
  int64_t next = now + cap_us;
  for (const auto& [id, c] : commands_) {
    if (c.pid > 0 && c.stopping && c.kill_at_us != 0) next = std::min(next, c.kill_at_us);
    if (c.pid == 0 && c.respawn_at_us != 0) next = std::min(next, c.respawn_at_us);
    if (!c.orphans.empty()) next = std::min(next, now + 10000);  // reap killed orphans soon
  }
  if (pending_bytes_ > 0) {
    if (pending_bytes_ >= static_cast<std::size_t>(options_.output_flush_bytes)) return 0;
    next = std::min(next, first_pending_us_ + options_.output_flush_us);
  }
  next = std::min(next, last_sample_us_ + options_.sample_period_us);
  for (const auto& [id, c] : commands_) {
    if (c.pid > 0) next = std::min(next, last_tree_scan_us_ + options_.tree_scan_period_us);
  }
  return std::max<int64_t>(0, next - now);
}

bool DeputyCore::Poll(int64_t max_wait_us, std::vector<pollfd>* extra) {
  std::vector<pollfd> fds;
  fds.push_back({g_sigchld_pipe[0], POLLIN, 0});
  std::vector<Command*> owners;
  for (auto& [id, c] : commands_) {
    if (c.pty_fd < 0) continue;
    fds.push_back({c.pty_fd, POLLIN, 0});
    owners.push_back(&c);
  }
  const std::size_t first_extra = fds.size();
  if (extra) {
    for (pollfd& p : *extra) {
      p.revents = 0;
      fds.push_back(p);
    }
  }
  const int64_t wait_us = std::min(max_wait_us, TimeToNextTimerUs(max_wait_us));
  const int timeout_ms = static_cast<int>((std::max<int64_t>(0, wait_us) + 999) / 1000);
  const int n = poll(fds.data(), fds.size(), timeout_ms);
  if (n > 0) {
    if (fds[0].revents) DrainSigchldPipe();
    for (std::size_t i = 0; i < owners.size(); ++i) {
      if (fds[i + 1].revents) ReadOutput(owners[i]);
    }
    if (extra) {
      for (std::size_t i = 0; i < extra->size(); ++i) (*extra)[i].revents = fds[first_extra + i].revents;
    }
  }
  bool changed = Reap();
  changed = RunTimers() || changed;
  return changed;
}

procman_lcm::deputy_info_t DeputyCore::Info(int64_t now_wall_us) {
  procman_lcm::deputy_info_t info;
  info.utime = now_wall_us;
  info.deputy_id = options_.deputy_id;
  info.cpu_load = host_stats_.cpu_load;
  info.phys_mem_total_bytes = host_stats_.phys_mem_total_bytes;
  info.phys_mem_free_bytes = host_stats_.phys_mem_free_bytes;
  info.swap_total_bytes = host_stats_.swap_total_bytes;
  info.swap_free_bytes = host_stats_.swap_free_bytes;
  for (const auto& [id, c] : commands_) {
    procman_lcm::cmd_status_t s;
    s.cmd = c.cmd;
    s.pid = c.pid;
    s.actual_runid = c.actual_runid;
    s.exit_code = c.exit_code;
    s.cpu_usage = c.cpu_usage;
    s.mem_vsize_bytes = c.vsize_bytes;
    s.mem_rss_bytes = c.rss_bytes;
    info.cmds.push_back(s);
  }
  info.ncmds = static_cast<int32_t>(info.cmds.size());
  return info;
}

std::optional<procman_lcm::output_t> DeputyCore::TakeOutput(int64_t now_wall_us, bool force) {
  if (pending_bytes_ == 0) return std::nullopt;
  const bool due = force ||
                   pending_bytes_ >= static_cast<std::size_t>(options_.output_flush_bytes) ||
                   MonotonicUs() - first_pending_us_ >= options_.output_flush_us;
  if (!due) return std::nullopt;
  procman_lcm::output_t out;
  out.utime = now_wall_us;
  out.deputy_id = options_.deputy_id;
  // At most two flush sizes per message (a drained child can leave more): the rest stays
  // pending, still due, for the next call.
  std::size_t budget = 2 * static_cast<std::size_t>(std::max(1, options_.output_flush_bytes));
  for (auto it = pending_output_.begin(); it != pending_output_.end() && budget > 0;) {
    const std::size_t n = std::min(budget, it->second.size());
    out.command_ids.push_back(it->first);
    out.text.push_back(it->second.substr(0, n));
    budget -= n;
    pending_bytes_ -= n;
    if (n == it->second.size()) {
      it = pending_output_.erase(it);
    } else {
      it->second.erase(0, n);
      ++it;
    }
  }
  out.num_commands = static_cast<int16_t>(out.command_ids.size());
  if (pending_bytes_ == 0) first_pending_us_ = 0;
  return out;
}

}  // namespace evp::procman
