#include "evp/procman/sheriff.h"

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <sstream>

#include "evp/common/log.h"
#include "evp/common/time.h"
#include "evp/procman/config.h"
#include "evp/procman/lcm_url.h"
#include "evp/procman/sheriff_core.h"
#include "procman_lcm/discovery_t.hpp"

namespace evp::procman {

namespace {

std::string FormatBytes(int64_t b) {
  char buf[32];
  if (b >= (int64_t{1} << 30)) {
    std::snprintf(buf, sizeof(buf), "%.1fG", b / 1073741824.0);
  } else if (b >= (1 << 20)) {
    std::snprintf(buf, sizeof(buf), "%.1fM", b / 1048576.0);
  } else {
    std::snprintf(buf, sizeof(buf), "%lldK", static_cast<long long>(b / 1024));
  }
  return buf;
}

std::string ProgramDir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return "";
  std::string p(buf, static_cast<std::size_t>(n));
  return p.substr(0, p.rfind('/'));
}

/// A local deputy process for lone-ranger mode.
class LocalDeputy {
 public:
  bool Start(const std::string& program, const std::string& url) {
    std::string prog = program;
    if (prog.empty()) {
      const std::string near = ProgramDir() + "/evp-deputy";
      prog = access(near.c_str(), X_OK) == 0 ? near : "evp-deputy";
    }
    pid_ = fork();
    if (pid_ < 0) return false;
    if (pid_ == 0) {
      setpgid(0, 0);  // a ^C on the terminal reaches the sheriff only; it stops the deputy
      sigset_t none;
      sigemptyset(&none);
      sigprocmask(SIG_SETMASK, &none, nullptr);
      execlp(prog.c_str(), prog.c_str(), "-i", "localhost", "-u", url.c_str(), (char*)nullptr);
      std::perror("evp-sheriff: cannot run evp-deputy");
      _exit(127);
    }
    spdlog::info("started local deputy 'localhost' ({}), pid {}", prog, pid_);
    return true;
  }
  /// SIGINT, wait (the deputy stops its commands within about 1 s), SIGKILL after `wait_us`.
  void Stop(int64_t wait_us) {
    if (pid_ <= 0) return;
    kill(pid_, SIGINT);
    const int64_t deadline = MonotonicUs() + wait_us;
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (MonotonicUs() > deadline) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      usleep(20000);  // bounded shutdown wait for a child process; no event to wait on
    }
    pid_ = -1;
  }
  ~LocalDeputy() { Stop(4000000); }

 private:
  pid_t pid_ = -1;
};

class SheriffNode {
 public:
  SheriffNode(const SheriffOptions& options, const Config& config, lcm::LCM* lcm,
              const std::string& sheriff_id)
      : options_(options),
        config_(config),
        lcm_(lcm),
        core_(config, options.lone_ranger ? "localhost" : HostName(), sheriff_id, options.observer) {
    interactive_ = !options.no_gui && isatty(STDIN_FILENO) && isatty(STDOUT_FILENO);
    if (!options.script.empty()) script_ = std::make_unique<ScriptRunner>(config, options.script);
  }

  int Run(const StopToken& stop, int stop_fd) {
    lcm_->subscribe(kChannelInfo, &SheriffNode::OnInfo, this)->setQueueCapacity(100);
    lcm_->subscribe(kChannelOrders, &SheriffNode::OnOrders, this)->setQueueCapacity(100);
    lcm_->subscribe(kChannelOutput, &SheriffNode::OnOutput, this)->setQueueCapacity(200);
    procman_lcm::discovery_t d;
    d.utime = WallTimeUs();
    d.transmitter_id = core_.sheriff_id();
    d.nonce = 0;
    lcm_->publish(kChannelDiscover, &d);
    const int64_t t0 = MonotonicUs();
    int64_t next_orders = t0 + options_.listen_before_orders_us;
    int64_t next_ui = t0;
    bool listening = true;
    bool stdin_open = interactive_;
    PrintHeadless("sheriff " + core_.sheriff_id() + (core_.observer() ? " (observer)" : "") +
                  ": " + std::to_string(core_.commands().size()) + " commands from " +
                  options_.config_path);
    while (!stop.StopRequested() && !quit_) {
      int64_t now = MonotonicUs();
      if (listening && now >= t0 + options_.listen_before_orders_us) listening = false;
      if (!listening && (core_.dirty() || now >= next_orders)) {
        SendOrders();
        next_orders = now + options_.orders_period_us;
      }
      if (!listening && script_ && !script_->finished()) {
        if (script_->Step(&core_, now)) {
          PrintHeadless(script_->TakeProgress());
          PrintHeadless("script \"" + script_->name() + "\" finished");
          if (core_.dirty()) SendOrders();
          if (!OnScriptDone()) break;
        }
        PrintHeadless(script_ ? script_->TakeProgress() : "");
        if (core_.dirty()) {
          SendOrders();
          next_orders = now + options_.orders_period_us;
        }
      }
      if (interactive_ && now >= next_ui) {
        DrawTable();
        next_ui = now + 1000000;
      }
      int64_t wait = next_orders - now;
      if (listening) wait = std::min(wait, t0 + options_.listen_before_orders_us - now);
      if (script_ && !script_->finished() && !listening) {
        wait = std::min(wait, script_->TimeToNextUs(now));
      }
      if (interactive_) wait = std::min(wait, next_ui - now);
      std::vector<pollfd> fds = {{lcm_->getFileno(), POLLIN, 0}};
      if (stop_fd >= 0) fds.push_back({stop_fd, POLLIN, 0});
      const std::size_t stdin_index = fds.size();
      if (stdin_open) fds.push_back({STDIN_FILENO, POLLIN, 0});
      const int timeout_ms = static_cast<int>((std::max<int64_t>(0, wait) + 999) / 1000);
      if (poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
        spdlog::error("poll failed");
        return kSheriffExitError;
      }
      if (fds[0].revents & POLLIN) {
        if (lcm_->handleTimeout(0) < 0) {
          spdlog::error("LCM receive failed");
          return kSheriffExitError;
        }
      }
      if (stdin_open && fds[stdin_index].revents) stdin_open = ReadCommandLines();
      ReportChanges();
    }
    if (!core_.observer()) SendOrders();  // the last word, in case a datagram was lost
    if (interactive_) DrawTable();
    return kSheriffExitOk;
  }

 private:
  // Returns false if the sheriff should exit now.
  bool OnScriptDone() {
    OnScriptComplete what = options_.on_script_complete;
    if (what == OnScriptComplete::kDefault) {
      what = interactive_ ? OnScriptComplete::kObserve : OnScriptComplete::kExit;
      if (interactive_) return true;  // keep controlling from the terminal
    }
    if (what == OnScriptComplete::kExit) return false;
    if (!core_.observer()) {
      core_.BecomeObserver();
      PrintHeadless("now an observer");
    }
    return true;
  }

  void SendOrders() {
    for (const procman_lcm::orders_t& o : core_.MakeOrders(WallTimeUs())) {
      lcm_->publish(kChannelOrders, &o);
    }
  }

  void PrintHeadless(const std::string& text) {
    if (text.empty()) return;
    if (interactive_) {
      message_ = text;
      while (!message_.empty() && message_.back() == '\n') message_.pop_back();
      const std::size_t nl = message_.rfind('\n');
      if (nl != std::string::npos) message_ = message_.substr(nl + 1);
      return;
    }
    std::string t = text;
    if (t.back() != '\n') t += '\n';
    std::fputs(t.c_str(), stdout);
    std::fflush(stdout);
  }

  void ReportChanges() {
    for (const SheriffCommand& c : core_.commands()) {
      const std::string key = c.spec.deputy + "/" + c.spec.id;
      const std::string status = c.Status();
      auto& last = last_status_[key];
      if (last == status) continue;
      last = status;
      PrintHeadless("[" + c.spec.deputy + "] " + c.spec.id + ": " + status +
                    (c.state.pid ? " (pid " + std::to_string(c.state.pid) + ")" : ""));
    }
  }

  void OnInfo(const lcm::ReceiveBuffer*, const std::string&, const procman_lcm::deputy_info_t* m) {
    const bool known = core_.deputies().count(m->deputy_id) > 0;
    core_.HandleInfo(*m, WallTimeUs());
    if (!known && core_.deputies().count(m->deputy_id)) {
      PrintHeadless("deputy '" + m->deputy_id + "' found");
    } else if (!core_.deputies().count(m->deputy_id) && !stale_warned_) {
      stale_warned_ = true;
      PrintHeadless("ignoring a report of deputy '" + m->deputy_id +
                    "' older than 30 s: check that the clocks agree");
    }
  }

  void OnOrders(const lcm::ReceiveBuffer*, const std::string&, const procman_lcm::orders_t* m) {
    auto other = core_.HandleOrders(*m);
    if (!other) return;
    if (!core_.observer()) {
      core_.BecomeObserver();
      PrintHeadless("another sheriff (" + *other + ") is sending orders: now an observer");
      if (script_ && !script_->finished()) {
        PrintHeadless("script \"" + script_->name() + "\" abandoned");
        script_.reset();
        if (!interactive_ && options_.on_script_complete != OnScriptComplete::kObserve) quit_ = true;
      }
    }
  }

  void OnOutput(const lcm::ReceiveBuffer*, const std::string&, const procman_lcm::output_t* m) {
    core_.HandleOutput(*m);
  }

  // Reads what the terminal sent and runs every complete line. False once stdin is closed.
  bool ReadCommandLines() {
    char buf[1024];
    const ssize_t n = read(STDIN_FILENO, buf, sizeof(buf));
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) return true;
    if (n <= 0) return false;
    input_.append(buf, static_cast<std::size_t>(n));
    std::size_t nl;
    while ((nl = input_.find('\n')) != std::string::npos) {
      const std::string line = input_.substr(0, nl);
      input_.erase(0, nl + 1);
      RunCommandLine(line);
    }
    return true;
  }

  void RunCommandLine(const std::string& line) {
    std::istringstream ss(line);
    std::string verb, name;
    ss >> verb >> name;
    if (verb.empty()) return;
    if (verb == "quit" || verb == "q" || verb == "exit") {
      quit_ = true;
      return;
    }
    if (verb == "script" && !name.empty()) {
      try {
        script_ = std::make_unique<ScriptRunner>(config_, name);
        message_ = "running script \"" + name + "\"";
      } catch (const ConfigError& e) {
        message_ = e.what();
      }
      DrawTable();
      return;
    }
    ScriptAction::Kind kind;
    if (verb == "start") {
      kind = ScriptAction::Kind::kStart;
    } else if (verb == "stop") {
      kind = ScriptAction::Kind::kStop;
    } else if (verb == "restart") {
      kind = ScriptAction::Kind::kRestart;
    } else {
      message_ = "commands: start|stop|restart NAME (command, group or everything), "
                 "script NAME, quit";
      DrawTable();
      return;
    }
    ScriptAction::Target target;
    if (core_.observer()) {
      message_ = "observer: not sending orders";
    } else if (!core_.ResolveName(name, &target)) {
      message_ = "no command or group \"" + name + "\"";
    } else {
      const int n = core_.Apply(kind, target, name);
      message_ = verb + " " + name + ": " + std::to_string(n) + " command(s)";
      SendOrders();
    }
    DrawTable();
  }

  void DrawTable() {
    std::string out = "\033[H\033[2J";
    char buf[512];
    std::snprintf(buf, sizeof(buf), "evp-sheriff %s%s   config %s\n\n",
                  core_.sheriff_id().c_str(), core_.observer() ? " [observer]" : "",
                  options_.config_path.c_str());
    out += buf;
    std::snprintf(buf, sizeof(buf), "%-16s %-10s %-12s %-26s %7s %5s %7s  %s\n", "COMMAND",
                  "DEPUTY", "GROUP", "STATUS", "PID", "CPU%", "MEM", "LAST OUTPUT");
    out += buf;
    for (const SheriffCommand& c : core_.commands()) {
      std::string last = c.last_output_line.substr(0, 60);
      std::snprintf(buf, sizeof(buf), "%-16s %-10s %-12s %-26s %7d %5.1f %7s  %s\n",
                    c.spec.id.c_str(), c.spec.deputy.c_str(), c.spec.group.c_str(),
                    c.Status().c_str(), c.state.pid, 100.0 * c.cpu_usage,
                    FormatBytes(c.mem_rss_bytes).c_str(), last.c_str());
      out += buf;
    }
    out += "\ndeputies:";
    const int64_t now = MonotonicUs();
    for (const auto& [id, heard] : core_.deputies()) {
      out += " " + id + " (" + std::to_string((now - heard) / 1000000) + " s ago)";
    }
    if (core_.deputies().empty()) out += " none yet";
    out += "\n";
    if (script_ && !script_->finished()) out += "script: " + script_->name() + " running\n";
    out += "\n" + message_ + "\n> start|stop|restart NAME, script NAME, quit: ";
    std::fputs(out.c_str(), stdout);
    std::fflush(stdout);
  }

  const SheriffOptions& options_;
  const Config& config_;
  lcm::LCM* lcm_;
  SheriffCore core_;
  std::unique_ptr<ScriptRunner> script_;
  bool interactive_ = false;
  bool quit_ = false;
  bool stale_warned_ = false;
  std::string message_;
  std::string input_;
  std::map<std::string, std::string> last_status_;
};

}  // namespace

int RunSheriff(const SheriffOptions& options, const StopToken& stop, int stop_fd) {
  const Config config = LoadConfigFile(options.config_path);
  if (!options.script.empty() && !config.FindScript(options.script)) {
    throw ConfigError("no script \"" + options.script + "\" in " + options.config_path);
  }
  const std::string url = ProcmanLcmUrl(options.lcm_url);
  // The local deputy first, so it inherits none of our sockets.
  LocalDeputy local;
  if (options.lone_ranger && !local.Start(options.deputy_program, url)) {
    spdlog::error("cannot start the local deputy");
    return kSheriffExitError;
  }
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    spdlog::error("cannot open LCM at {}", url);
    return kSheriffExitError;
  }
  const std::string sheriff_id =
      HostName() + ":" + std::to_string(getpid()) + ":" + std::to_string(WallTimeUs());
  SheriffNode node(options, config, &lcm, sheriff_id);
  const int code = node.Run(stop, stop_fd);
  local.Stop(4000000);
  return code;
}

}  // namespace evp::procman
