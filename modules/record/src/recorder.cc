// Runs lcm-logger as a child; forwards SIGINT and waits for it to flush.
#include "evp/record/recorder.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>

#include "evp/common/log.h"
#include "evp/common/time.h"
#include "evp/record/log_reader.h"

#ifndef SYS_pidfd_open
#define SYS_pidfd_open 434
#endif

namespace evp::record {

namespace fs = std::filesystem;

void RecordOptions::Check() const {
  EVP_CONFIG_CHECK(!dir.empty(), "dir is empty");
  EVP_CONFIG_CHECK(!prefix.empty() && prefix.find('/') == std::string::npos,
                   "prefix must be a non-empty file name part");
  EVP_CONFIG_CHECK(!channels.empty(), "channels regex is empty");
  EVP_CONFIG_CHECK(split_mb >= 0, "split_mb must be >= 0");
  EVP_CONFIG_CHECK(stop_timeout_s > 0 && stop_timeout_s <= 6,
                   "stop_timeout_s must be in (0, 6] (procman allows 7 s)");
  transport.Check();
}

namespace {

std::string DatedBase(const RecordOptions& o) {
  const std::time_t now = std::time(nullptr);
  std::tm tm {};
  localtime_r(&now, &tm);
  char stamp[64];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%d-%H%M%S", &tm);
  return (fs::path(o.dir) / (o.prefix + "-" + stamp + ".lcm")).string();
}

}  // namespace

std::vector<std::string> LoggerCommand(const RecordOptions& o) {
  return {o.logger,
          "--lcm-url=" + transport::MakeLcmUrl(o.transport),
          "-c", o.channels,
          "-i",  // never overwrite; names get .00, .01, ... (needed by --split-mb)
          "--flush-interval=100"};
}

Recorder::Recorder(const RecordOptions& options) : options_(options) {
  options_.Check();
  std::error_code ec;
  fs::create_directories(options_.dir, ec);
  if (ec) throw RecordError("cannot create log folder " + options_.dir + ": " + ec.message());
  std::vector<std::string> argv = LoggerCommand(options_);
  if (options_.split_mb > 0) argv.push_back("--split-mb=" + std::to_string(options_.split_mb));
  first_name_prefix_ = DatedBase(options_);
  argv.push_back(first_name_prefix_);
  start_wall_us_ = WallTimeUs();

  // A pipe closed on exec tells the parent whether exec worked.
  int exec_pipe[2];
  if (pipe2(exec_pipe, O_CLOEXEC) != 0) throw RecordError("pipe: " + std::string(std::strerror(errno)));
  pid_ = fork();
  if (pid_ < 0) throw RecordError("fork: " + std::string(std::strerror(errno)));
  if (pid_ == 0) {
    // Own process group: a terminal's Ctrl-C reaches only evp-record, which forwards it once.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGINT);  // if evp-record dies, the logger still flushes and exits
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGHUP, SIG_DFL);
    signal(SIGPIPE, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    execvp(args[0], args.data());
    const int err = errno;
    [[maybe_unused]] ssize_t w = write(exec_pipe[1], &err, sizeof err);
    _exit(127);
  }
  close(exec_pipe[1]);
  int child_errno = 0;
  const ssize_t n = read(exec_pipe[0], &child_errno, sizeof child_errno);
  close(exec_pipe[0]);
  if (n == sizeof child_errno) {
    waitpid(pid_, nullptr, 0);
    exited_ = true;
    throw RecordError("cannot run " + options_.logger + ": " + std::strerror(child_errno) +
                      " (install liblcm-bin)");
  }
  pidfd_ = static_cast<int>(syscall(SYS_pidfd_open, pid_, 0));
  std::string cmd;
  for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
  spdlog::info("started {} (pid {})", cmd, pid_);
}

Recorder::~Recorder() {
  Stop();
  if (pidfd_ >= 0) close(pidfd_);
}

bool Recorder::Reap(int timeout_ms) {
  if (exited_) return true;
  const int64_t deadline = MonotonicUs() + int64_t{timeout_ms} * 1000;
  while (true) {
    int status = 0;
    const pid_t w = waitpid(pid_, &status, WNOHANG);
    if (w == pid_) {
      exited_ = true;
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return true;
    }
    const int64_t left_ms = (deadline - MonotonicUs()) / 1000;
    if (left_ms <= 0) return false;
    if (pidfd_ >= 0) {
      pollfd p{pidfd_, POLLIN, 0};
      poll(&p, 1, static_cast<int>(std::min<int64_t>(left_ms, 1000)));
    } else {
      usleep(10000);  // no pidfd (old kernel): short waits
    }
  }
}

bool Recorder::WaitUntilStop(const StopToken& stop) {
  while (!stop.StopRequested()) {
    if (exited_) return false;
    if (pidfd_ >= 0) {
      pollfd p[2] = {{pidfd_, POLLIN, 0}, {ShutdownFd(), POLLIN, 0}};
      poll(p, ShutdownFd() >= 0 ? 2 : 1, 200);
    } else {
      stop.WaitFor(std::chrono::milliseconds(100));
    }
    if (Reap(0)) return stop.StopRequested();
  }
  return true;
}

int Recorder::Stop() {
  if (pid_ <= 0) return status_;
  if (!exited_) {
    kill(pid_, SIGINT);
    if (!Reap(static_cast<int>(options_.stop_timeout_s * 1000))) {
      spdlog::error("{} did not stop within {} s after SIGINT: killing it", options_.logger,
                    options_.stop_timeout_s);
      kill(pid_, SIGKILL);
      Reap(2000);
    }
  }
  return status_;
}

std::vector<std::string> Recorder::Files() const {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.dir, ec)) {
    const std::string p = e.path().string();
    if (p.rfind(first_name_prefix_ + ".", 0) == 0) out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace evp::record
