#include "evp/common/stop_token.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <thread>

namespace evp {

StopToken::StopToken() : state_(std::make_shared<State>()) {}

void StopToken::RequestStop() const {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stop = true;
  }
  state_->cv.notify_all();
}

bool StopToken::StopRequested() const { return state_->stop.load(); }

bool StopToken::WaitFor(std::chrono::microseconds timeout) const {
  std::unique_lock<std::mutex> lock(state_->mutex);
  return state_->cv.wait_for(lock, timeout, [&] { return state_->stop.load(); });
}

namespace {

int g_pipe[2] = {-1, -1};
std::atomic<int> g_signals{0};

void OnSignal(int) {
  const int n = ++g_signals;
  if (n >= 3) _exit(130);
  const char c = 's';
  [[maybe_unused]] ssize_t r = write(g_pipe[1], &c, 1);
}

}  // namespace

StopToken InstallShutdownHandlers() {
  static StopToken token;
  static std::once_flag once;
  std::call_once(once, [] {
    if (pipe(g_pipe) != 0) std::abort();
    for (int fd : g_pipe) fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
    struct sigaction sa {};
    sa.sa_handler = OnSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGHUP, &sa, nullptr);
    signal(SIGPIPE, SIG_IGN);
    // A watcher thread turns the async-signal-safe pipe write into a token stop.
    std::thread([] {
      char c;
      while (true) {
        fd_set set;
        FD_ZERO(&set);
        FD_SET(g_pipe[0], &set);
        if (select(g_pipe[0] + 1, &set, nullptr, nullptr, nullptr) > 0 &&
            read(g_pipe[0], &c, 1) == 1) {
          token.RequestStop();
          // Leave a byte so ShutdownFd() stays readable for poll loops.
          [[maybe_unused]] ssize_t r = write(g_pipe[1], &c, 1);
          return;
        }
      }
    }).detach();
  });
  return token;
}

int ShutdownFd() { return g_pipe[0]; }

}  // namespace evp
