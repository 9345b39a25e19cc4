#pragma once
/// Low-level process control for the deputy: starting a command in a pseudo-terminal, finding
/// a command's process tree in /proc, signalling it, and reading CPU and memory use.

#include <sys/types.h>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "evp/procman/exec_split.h"

namespace evp::procman {

/// A started child: its pid and the pty master (non-blocking, close-on-exec) that carries its
/// merged stdout and stderr.
struct SpawnedChild {
  pid_t pid = -1;
  int pty_fd = -1;
};

/// Starts `line` with forkpty + execvp: the child is a session and process-group leader
/// (pid == sid == pgid), with default signal dispositions, an empty signal mask, no inherited
/// descriptors but the pty, and `line.env` added to the environment. Echo and CR/LF output
/// translation are off. If exec fails the child prints the reason and exits 127.
/// Returns false (and sets *error) if the pty or the fork fails. Any thread may call it.
bool SpawnInPty(const ExecLine& line, SpawnedChild* child, std::string* error);

/// One entry of /proc/PID/stat.
struct ProcStat {
  pid_t pid = 0;
  pid_t ppid = 0;
  pid_t pgid = 0;
  pid_t sid = 0;
  char state = '?';
  uint64_t cpu_ticks = 0;   ///< utime + stime, clock ticks
  int64_t vsize_bytes = 0;
  int64_t rss_bytes = 0;
};

/// Reads /proc/PID/stat; false if the process is gone.
bool ReadProcStat(pid_t pid, ProcStat* out);

/// Every process in /proc (zombies included).
std::vector<ProcStat> ListProcesses();

/// The processes that belong to the command whose main child is `root`: `root` itself, every
/// process in its session or process group (they survive the root's exit: orphans), and every
/// descendant of those by parent links. `procs` is a ListProcesses() snapshot.
std::set<pid_t> CommandProcesses(pid_t root, const std::vector<ProcStat>& procs);

/// Sends `sig` to every pid in `pids` (ignoring those already gone). Returns how many got it.
int SignalAll(const std::set<pid_t>& pids, int sig);

/// Machine-wide figures for deputy_info_t.
struct HostStats {
  float cpu_load = 0;  ///< busy fraction of all CPUs since the previous call, [0, 1]
  int64_t phys_mem_total_bytes = 0;
  int64_t phys_mem_free_bytes = 0;  ///< MemAvailable
  int64_t swap_total_bytes = 0;
  int64_t swap_free_bytes = 0;
};

/// Samples /proc/stat and /proc/meminfo. Keeps the previous CPU sample to compute load.
class HostSampler {
 public:
  HostStats Sample();

 private:
  uint64_t last_total_ = 0;
  uint64_t last_idle_ = 0;
};

/// Clock ticks per second (sysconf(_SC_CLK_TCK)).
long TicksPerSecond();
/// Number of online CPUs.
int NumCpus();

}  // namespace evp::procman
