#pragma once
// Test helper: runs a program with arguments, capturing stdout and stderr, optionally sending
// it SIGINT after a delay.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace evp::test {

inline std::string BinDir() {
  const char* d = std::getenv("EVP_BIN_DIR");
  return d ? d : "bin";
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct ProcessResult {
  int exit_code = -1;   ///< exit status, or 128 + signal
  std::string out;
  std::string err;
  double seconds = 0;   ///< wall time from start to exit
  double stop_seconds = -1;  ///< from SIGINT to exit, if one was sent
};

/// A child process started with Start(); output goes to files in `tmp`.
class Child {
 public:
  Child(const std::vector<std::string>& argv, const std::string& tmp) : tmp_(tmp) {
    out_ = tmp + "/out-" + std::to_string(counter()++);
    err_ = out_ + ".err";
    t0_ = std::chrono::steady_clock::now();
    pid_ = fork();
    if (pid_ == 0) {
      setpgid(0, 0);
      const int o = open(out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = open(err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(o, 1);
      dup2(e, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  pid_t pid() const { return pid_; }
  /// The file the child's stdout goes to.
  const std::string& out_path() const { return out_; }
  /// Waits up to `timeout_s` until the child's stderr (or stdout) contains `text`.
  bool WaitForOutput(const std::string& text, double timeout_s = 30) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      if (ReadFile(err_).find(text) != std::string::npos || ReadFile(out_).find(text) != std::string::npos) {
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a file has no change event here
    }
    return false;
  }
  void Signal(int sig) {
    if (sig == SIGINT) sigint_at_ = std::chrono::steady_clock::now();
    kill(pid_, sig);
  }
  /// Waits up to `timeout_s` (then SIGKILL, exit_code -1).
  ProcessResult Wait(double timeout_s = 60) {
    ProcessResult r;
    int status = 0;
    const auto deadline = t0_ + std::chrono::duration<double>(timeout_s);
    while (true) {
      const pid_t w = waitpid(pid_, &status, WNOHANG);
      if (w == pid_) break;
      if (std::chrono::steady_clock::now() > deadline) {
        kill(-pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        status = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // child exit has no fd to wait on
    }
    const auto t1 = std::chrono::steady_clock::now();
    r.seconds = std::chrono::duration<double>(t1 - t0_).count();
    if (sigint_at_.time_since_epoch().count() != 0) {
      r.stop_seconds = std::chrono::duration<double>(t1 - sigint_at_).count();
    }
    if (status == -1) {
      r.exit_code = -1;
    } else if (WIFEXITED(status)) {
      r.exit_code = WEXITSTATUS(status);
    } else if (WIFSIGNALED(status)) {
      r.exit_code = 128 + WTERMSIG(status);
    }
    r.out = ReadFile(out_);
    r.err = ReadFile(err_);
    return r;
  }

 private:
  static int& counter() {
    static int n = 0;
    return n;
  }
  std::string tmp_, out_, err_;
  pid_t pid_ = -1;
  std::chrono::steady_clock::time_point t0_;
  std::chrono::steady_clock::time_point sigint_at_{};
};

inline ProcessResult RunProcess(const std::vector<std::string>& argv, const std::string& tmp,
                         double timeout_s = 60) {
  Child c(argv, tmp);
  return c.Wait(timeout_s);
}

}  // namespace evp::test
