#pragma once
// Test helpers: programs run as child processes with their output in a file, and a /proc scan
// for the processes a test started.

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace evp::procman::test {

/// The directory of the built programs (EVP_BIN_DIR, set by evp_add_test).
inline std::string BinDir() {
  const char* d = std::getenv("EVP_BIN_DIR");
  return d ? d : "bin";
}

/// A fresh temporary directory, removed with its contents when the object goes.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/evp-procman-test-XXXXXX";
    const char* d = mkdtemp(tmpl);
    path_ = d ? d : "";
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

/// A program run from a test: stdout and stderr go to `log_path`. Killed (SIGKILL) and reaped
/// on destruction if still running.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, std::string log_path)
      : log_path_(std::move(log_path)) {
    std::vector<char*> args;
    std::vector<std::string> copy = argv;
    for (auto& a : copy) args.push_back(a.data());
    args.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      const int null = open("/dev/null", O_RDONLY);
      dup2(null, 0);
      execvp(args[0], args.data());
      _exit(127);
    }
  }
  /// SIGTERM first (a deputy then stops its commands), SIGKILL after 3 s.
  ~ChildProcess() {
    if (pid_ > 0 && !status_) {
      kill(pid_, SIGTERM);
      if (!Wait(3000)) {
        kill(pid_, SIGKILL);
        int st = 0;
        waitpid(pid_, &st, 0);
      }
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// The raw wait status once exited within `timeout_ms`, else nullopt.
  std::optional<int> Wait(int timeout_ms) {
    if (status_) return status_;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (true) {
      int st = 0;
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        status_ = st;
        return status_;
      }
      if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // no child-exit event here
    }
  }
  /// Exit code if it exited normally within `timeout_ms`; -1 if killed by a signal, -2 if
  /// still running.
  int ExitCode(int timeout_ms) {
    auto st = Wait(timeout_ms);
    if (!st) return -2;
    return WIFEXITED(*st) ? WEXITSTATUS(*st) : -1;
  }
  void Signal(int sig) {
    if (!status_) kill(pid_, sig);
  }
  std::string Output() const { return ReadFile(log_path_); }
  /// Waits until the output contains `text`.
  bool WaitForOutput(const std::string& text, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (Output().find(text) == std::string::npos) {
      if (std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // polling a log file
    }
    return true;
  }

 private:
  std::string log_path_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// Live (non-zombie) processes whose command line (arguments joined by spaces) starts with
/// `prefix`.
inline std::vector<pid_t> FindProcesses(const std::string& prefix) {
  std::vector<pid_t> out;
  DIR* d = opendir("/proc");
  if (!d) return out;
  while (struct dirent* e = readdir(d)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (pid <= 0 || *end) continue;
    std::string cmdline = ReadFile("/proc/" + std::string(e->d_name) + "/cmdline");
    for (char& c : cmdline) {
      if (c == '\0') c = ' ';
    }
    if (cmdline.rfind(prefix, 0) != 0) continue;
    const std::string stat = ReadFile("/proc/" + std::string(e->d_name) + "/stat");
    const std::size_t close = stat.rfind(')');
    if (close != std::string::npos && close + 2 < stat.size() && stat[close + 2] == 'Z') continue;
    out.push_back(static_cast<pid_t>(pid));
  }
  closedir(d);
  return out;
}

/// Waits until `pred` holds, polling every 20 ms; true if it did within `timeout_ms`.
template <class Pred>
bool Eventually(Pred pred, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace evp::procman::test

namespace evp::procman::test {

/// Writes stand-ins for the EVP programs the project configs name (evp-camera, evp-flight,
/// evp-slam, evp-record, evp-fly-mission) into `dir`, for testing the configs' orchestration before
/// the real programs run under procman. Each logs its arguments to $EVP_PM_TEST_DIR/<name>.args;
/// the long-running ones run until SIGINT/SIGTERM and then exit 0; evp-fly-mission "flies" for
/// 1 s and writes $EVP_PM_TEST_DIR/mission.done.
inline void WriteFakeEvpPrograms(const std::string& dir) {
  const char* long_running[] = {"evp-camera", "evp-flight", "evp-slam", "evp-record"};
  for (const char* name : long_running) {
    const std::string path = dir + "/" + name;
    WriteFile(path,
              "#!/bin/bash\n"
              "echo \"$@\" >> \"$EVP_PM_TEST_DIR/" + std::string(name) + ".args\"\n"
              "trap 'echo stopping; exit 0' INT TERM\n"
              "echo running\n"
              "sleep 100000 &\n"  // one fork only: a forked child shows our command line
              "wait $!\n");
    chmod(path.c_str(), 0755);
  }
  const std::string mission = dir + "/evp-fly-mission";
  WriteFile(mission,
            "#!/bin/bash\n"
            "echo \"$@\" >> \"$EVP_PM_TEST_DIR/evp-fly-mission.args\"\n"
            "sleep 1\n"
            "echo done > \"$EVP_PM_TEST_DIR/mission.done\"\n");
  chmod(mission.c_str(), 0755);
}

}  // namespace evp::procman::test
