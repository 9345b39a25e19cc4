#pragma once
/// Cooperative cancellation, and the process-wide shutdown request set by SIGINT/SIGTERM.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>

namespace evp {

/// A shared flag: one side requests stop, any number of threads observe it or wait on it.
/// Copies share the same state. Thread-safe.
class StopToken {
 public:
  StopToken();
  void RequestStop() const;
  bool StopRequested() const;
  /// Waits until stop is requested or `timeout` passes; true if stop was requested.
  bool WaitFor(std::chrono::microseconds timeout) const;

 private:
  struct State {
    std::atomic<bool> stop{false};
    std::mutex mutex;
    std::condition_variable cv;
  };
  std::shared_ptr<State> state_;
};

/// Installs SIGINT/SIGTERM/SIGHUP handlers that request stop on the returned token (the same
/// token every call). The first signal asks nicely; a third forces exit(130).
StopToken InstallShutdownHandlers();

/// A file descriptor that becomes readable when shutdown was requested by a signal
/// (for poll/select loops). Valid after InstallShutdownHandlers().
int ShutdownFd();

}  // namespace evp
