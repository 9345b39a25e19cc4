#pragma once
/// The deputy's command table: starts, stops, watches and respawns the commands its orders
/// name. No LCM here: orders go in as procman_lcm::orders_t, status and output come out as
/// procman_lcm::deputy_info_t / output_t, and the caller publishes them.
///
/// One thread owns a DeputyCore and calls every method. It needs SIGCHLD, which it catches
/// with a process-wide handler installed by the constructor (writes to a self-pipe).

#include <poll.h>
#include <sys/types.h>

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "evp/procman/process.h"
#include "procman_lcm/deputy_info_t.hpp"
#include "procman_lcm/orders_t.hpp"
#include "procman_lcm/output_t.hpp"

namespace evp::procman {

/// Tunables of the deputy core.
struct DeputyCoreOptions {
  std::string deputy_id = "localhost";
  int64_t respawn_min_us = 10000;      ///< first auto-respawn delay, microseconds
  int64_t respawn_max_us = 1000000;    ///< the delay doubles up to this, microseconds
  int64_t respawn_reset_run_us = 1000000;  ///< a run at least this long resets the delay
  int output_flush_bytes = 4096;       ///< flush output once this much is pending, bytes
  int64_t output_flush_us = 10000;     ///< flush output at least this often, microseconds
  int64_t max_orders_age_us = 60000000;  ///< older orders are ignored (clocks disagree)
  int64_t sample_period_us = 1000000;  ///< CPU/memory sampling period, microseconds
  /// How often the process trees of running commands are rescanned, so that descendants that
  /// left the command's session are still known (and killed) when the main child exits.
  int64_t tree_scan_period_us = 250000;
  /// Reap exited children that are no command's main process (set when the deputy is a child
  /// subreaper and inherits orphans). Leave false in a process that has other children.
  bool reap_strays = false;
};

/// The commands of one deputy and their processes.
class DeputyCore {
 public:
  explicit DeputyCore(DeputyCoreOptions options);
  /// Kills (SIGKILL) and reaps every process still running: the owner should StopAll first.
  ~DeputyCore();
  DeputyCore(const DeputyCore&) = delete;
  DeputyCore& operator=(const DeputyCore&) = delete;

  /// Applies orders (wall clock `now_wall_us` for the age check). Returns true if anything
  /// changed (the caller then publishes Info at once). Orders for another deputy are ignored.
  bool HandleOrders(const procman_lcm::orders_t& orders, int64_t now_wall_us);

  /// Waits up to `max_wait_us` for child output, child exits or one of `extra` (whose revents
  /// are filled in), handles what happened, and runs due timers (stop escalation, respawn,
  /// output flush). Returns true if a command's status changed.
  bool Poll(int64_t max_wait_us, std::vector<pollfd>* extra = nullptr);

  /// Microseconds until the next timer of the core (stop deadline, respawn, flush, sample);
  /// at most `cap_us`.
  int64_t TimeToNextTimerUs(int64_t cap_us) const;

  /// Asks every command to stop (stop_signal, then SIGKILL after `kill_after_us`, or after
  /// its own stop_time_allowed if `kill_after_us` < 0), and forgets their orders: none starts
  /// again. Returns true if any was running.
  bool StopAll(int64_t kill_after_us = -1);
  /// True if no command has a live process (main child or killed orphan not yet gone).
  bool AllStopped() const;

  /// The status message (utime = `now_wall_us`).
  procman_lcm::deputy_info_t Info(int64_t now_wall_us);

  /// Pending output, if a flush is due (or `force`); nullopt otherwise. One message carries at
  /// most 2 * output_flush_bytes: call again until nullopt.
  std::optional<procman_lcm::output_t> TakeOutput(int64_t now_wall_us, bool force = false);

  /// Adds a deputy message (not from a child) for `command_id` to the output.
  void AddMessage(const std::string& command_id, const std::string& text);

  /// Per-command view for tests and logs.
  struct CommandView {
    std::string id;
    pid_t pid = 0;
    int32_t actual_runid = 0;
    int32_t exit_code = 0;
    int starts = 0;  ///< how many times a process was started for this command
    int64_t started_us = 0;  ///< monotonic time of the last start
    int64_t exited_us = 0;   ///< monotonic time the last run was reaped
  };
  std::optional<CommandView> Find(const std::string& command_id) const;
  std::vector<std::string> CommandIds() const;

  const DeputyCoreOptions& options() const { return options_; }

 private:
  struct Command {
    procman_lcm::cmd_t cmd;         // last spec from the orders
    int32_t desired_runid = 0;
    bool force_quit = false;
    bool in_orders = true;          // false: being removed
    int32_t actual_runid = 0;
    int32_t exit_code = 0;
    pid_t pid = 0;
    int pty_fd = -1;
    bool stopping = false;          // we sent the stop signal
    int64_t kill_at_us = 0;         // SIGKILL deadline while stopping (monotonic)
    int64_t respawn_at_us = 0;      // 0 = no respawn scheduled (monotonic)
    int64_t respawn_delay_us = 0;
    int64_t started_us = 0;
    int64_t exited_us = 0;
    int starts = 0;
    std::set<pid_t> members;        // last known process tree
    std::set<pid_t> orphans;        // killed descendants left to reap (if they are ours)
    uint64_t last_ticks = 0;
    int64_t last_sample_us = 0;
    float cpu_usage = 0;
    int64_t vsize_bytes = 0;
    int64_t rss_bytes = 0;
  };

  bool Decide(Command* c);
  bool Start(Command* c);
  void Stop(Command* c, int64_t kill_after_us);
  /// Reads what the child wrote; stops once a flush is due unless `drain` (the child is gone:
  /// read everything before closing).
  void ReadOutput(Command* c, bool drain = false);
  void CloseOutput(Command* c);
  bool Reap();
  bool RunTimers();
  void Sample();
  void UpdateTrees(const std::vector<ProcStat>& procs);
  void ReapOrphans();
  void ReapStrays();

  DeputyCoreOptions options_;
  std::map<std::string, Command> commands_;
  std::map<std::string, std::string> pending_output_;
  std::size_t pending_bytes_ = 0;
  int64_t first_pending_us_ = 0;
  int64_t last_sample_us_ = 0;
  int64_t last_tree_scan_us_ = 0;
  int64_t last_stale_warning_us_ = 0;
  HostSampler host_;
  HostStats host_stats_;
};

}  // namespace evp::procman
