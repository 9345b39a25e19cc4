#include "evp/procman/process.h"

#include <dirent.h>
#include <fcntl.h>
#include <pthread.h>
#include <pty.h>
#include <signal.h>
#include <sys/syscall.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace evp::procman {

bool SpawnInPty(const ExecLine& line, SpawnedChild* child, std::string* error) {
  // Everything the child needs is built before fork: after fork in a threaded process only
  // async-signal-safe calls are allowed.
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) {
    const char* eq = std::strchr(*e, '=');
    const std::string name = eq ? std::string(*e, eq - *e) : std::string(*e);
    bool overridden = false;
    for (const auto& kv : line.env) overridden = overridden || kv.first == name;
    if (!overridden) env_strings.emplace_back(*e);
  }
  for (const auto& kv : line.env) env_strings.push_back(kv.first + "=" + kv.second);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> args = line.argv;
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // PATH lookup uses the PATH the command will see.
  std::string path_value;
  if (const char* p = std::getenv("PATH")) path_value = p;
  for (const auto& kv : line.env) {
    if (kv.first == "PATH") path_value = kv.second;
  }
  std::vector<std::string> candidates;
  if (args[0].find('/') != std::string::npos) {
    candidates.push_back(args[0]);
  } else {
    std::stringstream ss(path_value.empty() ? "/usr/local/bin:/usr/bin:/bin" : path_value);
    std::string dir;
    while (std::getline(ss, dir, ':')) candidates.push_back((dir.empty() ? "." : dir) + "/" + args[0]);
  }
  std::string not_found = "evp-deputy: cannot execute '" + args[0] + "': ";

  struct termios tio {};
  cfmakeraw(&tio);
  tio.c_oflag &= ~(ONLCR | OPOST);
  tio.c_lflag &= ~(ECHO | ICANON);
  tio.c_lflag |= ISIG;  // keep ^C semantics for the child
  tio.c_cc[VMIN] = 1;
  struct winsize ws {};
  ws.ws_row = 24;
  ws.ws_col = 160;
  int master = -1;
  // Block every signal across the fork so that no handler of ours runs in the child before it
  // has reset the dispositions (a handler there would act for the deputy).
  sigset_t all, saved;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &saved);
  const pid_t pid = forkpty(&master, nullptr, &tio, &ws);
  if (pid < 0) {
    const int err = errno;
    pthread_sigmask(SIG_SETMASK, &saved, nullptr);
    *error = std::string("forkpty: ") + std::strerror(err);
    return false;
  }
  if (pid == 0) {
    for (int sig = 1; sig < NSIG; ++sig) signal(sig, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    syscall(SYS_close_range, 3U, ~0U, 0U);
    int err = ENOENT;
    for (const std::string& c : candidates) {
      execve(c.c_str(), argv.data(), envp.data());
      if (errno != ENOENT && errno != ENOTDIR) err = errno;
    }
    const char* why = strerror(err);  // not strictly async-signal-safe; we exit right after
    [[maybe_unused]] ssize_t r = write(2, not_found.data(), not_found.size());
    r = write(2, why, std::strlen(why));
    r = write(2, "\n", 1);
    _exit(127);
  }
  pthread_sigmask(SIG_SETMASK, &saved, nullptr);
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  fcntl(master, F_SETFD, FD_CLOEXEC);
  child->pid = pid;
  child->pty_fd = master;
  return true;
}

bool ReadProcStat(pid_t pid, ProcStat* out) {
  char path[64];
  std::snprintf(path, sizeof(path), "/proc/%d/stat", static_cast<int>(pid));
  FILE* f = std::fopen(path, "r");
  if (!f) return false;
  char buf[1024];
  const size_t n = std::fread(buf, 1, sizeof(buf) - 1, f);
  std::fclose(f);
  buf[n] = 0;
  // The command name is in parentheses and may contain spaces: parse after the last ')'.
  const char* close = std::strrchr(buf, ')');
  if (!close) return false;
  char state = '?';
  int ppid = 0, pgrp = 0, session = 0;
  unsigned long long utime = 0, stime = 0, vsize = 0;
  long long rss = 0;
  // Fields after ')': state(3) ppid(4) pgrp(5) session(6) tty_nr tpgid flags minflt cminflt
  // majflt cmajflt utime(14) stime(15) cutime cstime priority nice num_threads itrealvalue
  // starttime vsize(23) rss(24)
  const int got = std::sscanf(close + 1,
                              " %c %d %d %d %*d %*d %*u %*u %*u %*u %*u %llu %llu %*d %*d %*d %*d "
                              "%*d %*d %*u %llu %lld",
                              &state, &ppid, &pgrp, &session, &utime, &stime, &vsize, &rss);
  if (got < 4) return false;
  out->pid = pid;
  out->state = state;
  out->ppid = ppid;
  out->pgid = pgrp;
  out->sid = session;
  out->cpu_ticks = utime + stime;
  out->vsize_bytes = static_cast<int64_t>(vsize);
  static const long page = sysconf(_SC_PAGESIZE);
  out->rss_bytes = static_cast<int64_t>(rss) * page;
  return true;
}

std::vector<ProcStat> ListProcesses() {
  std::vector<ProcStat> out;
  DIR* d = opendir("/proc");
  if (!d) return out;
  while (struct dirent* e = readdir(d)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (pid <= 0 || *end != 0) continue;
    ProcStat st;
    if (ReadProcStat(static_cast<pid_t>(pid), &st)) out.push_back(st);
  }
  closedir(d);
  return out;
}

std::set<pid_t> CommandProcesses(pid_t root, const std::vector<ProcStat>& procs) {
  std::set<pid_t> members;
  members.insert(root);
  for (const ProcStat& p : procs) {
    if (p.sid == root || p.pgid == root) members.insert(p.pid);
  }
  std::multimap<pid_t, pid_t> children;
  for (const ProcStat& p : procs) children.emplace(p.ppid, p.pid);
  std::vector<pid_t> todo(members.begin(), members.end());
  while (!todo.empty()) {
    const pid_t p = todo.back();
    todo.pop_back();
    auto range = children.equal_range(p);
    for (auto it = range.first; it != range.second; ++it) {
      if (members.insert(it->second).second) todo.push_back(it->second);
    }
  }
  return members;
}

int SignalAll(const std::set<pid_t>& pids, int sig) {
  int n = 0;
  for (pid_t p : pids) {
    if (p > 1 && kill(p, sig) == 0) ++n;
  }
  return n;
}

HostStats HostSampler::Sample() {
  HostStats s;
  {
    std::ifstream in("/proc/stat");
    std::string cpu;
    uint64_t v[10] = {0};
    in >> cpu;
    for (auto& x : v) in >> x;
    uint64_t total = 0;
    for (auto x : v) total += x;
    const uint64_t idle = v[3] + v[4];
    if (last_total_ != 0 && total > last_total_) {
      const double dt = static_cast<double>(total - last_total_);
      const double di = static_cast<double>(idle - last_idle_);
      s.cpu_load = static_cast<float>(std::min(1.0, std::max(0.0, 1.0 - di / dt)));
    }
    last_total_ = total;
    last_idle_ = idle;
  }
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  int64_t kb = 0;
  while (in >> key >> kb) {
    std::getline(in, unit);
    if (key == "MemTotal:") s.phys_mem_total_bytes = kb * 1024;
    if (key == "MemAvailable:") s.phys_mem_free_bytes = kb * 1024;
    if (key == "SwapTotal:") s.swap_total_bytes = kb * 1024;
    if (key == "SwapFree:") s.swap_free_bytes = kb * 1024;
  }
  return s;
}

long TicksPerSecond() {
  static const long t = sysconf(_SC_CLK_TCK);
  return t > 0 ? t : 100;
}

int NumCpus() {
  static const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

}  // namespace evp::procman
