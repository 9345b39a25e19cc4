#pragma once
/// The sheriff's model: the commands of a config with their desired run ids, what the deputies
/// report, the orders to send, and scripts. No LCM here: messages go in and out as
/// procman_lcm structs; the caller publishes. One thread owns it.

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "evp/procman/config.h"
#include "evp/procman/run_id.h"
#include "procman_lcm/deputy_info_t.hpp"
#include "procman_lcm/orders_t.hpp"
#include "procman_lcm/output_t.hpp"

namespace evp::procman {

/// One command as the sheriff sees it.
struct SheriffCommand {
  CommandSpec spec;            ///< deputy resolved (never "")
  SheriffCmdState state;
  float cpu_usage = 0;         ///< [0, 1], as reported
  int64_t mem_rss_bytes = 0;   ///< as reported
  int64_t mem_vsize_bytes = 0;
  std::string last_output_line;
  std::string Status() const { return StatusString(state); }
};

/// The sheriff's state. Not thread-safe: one owner thread.
class SheriffCore {
 public:
  /// `default_deputy` replaces an absent deputy attribute (the host name); `sheriff_id` goes in
  /// every order.
  SheriffCore(const Config& config, const std::string& default_deputy, std::string sheriff_id,
              bool observer);

  const std::string& sheriff_id() const { return sheriff_id_; }
  bool observer() const { return observer_; }
  /// Stops sending orders from now on.
  void BecomeObserver() { observer_ = true; }

  /// A deputy's report. Ignored if older than `max_info_age_us` by `now_wall_us`.
  /// Returns true if any command's status string or run ids changed.
  bool HandleInfo(const procman_lcm::deputy_info_t& info, int64_t now_wall_us);

  /// Orders seen on the bus. Orders from another sheriff: returns that sheriff's id, and
  /// (observers) takes its desired run ids for display. Our own: nullopt.
  std::optional<std::string> HandleOrders(const procman_lcm::orders_t& orders);

  /// Child output: keeps the last non-empty line per command.
  void HandleOutput(const procman_lcm::output_t& output);

  /// The commands an action target names (all for kEverything).
  std::vector<SheriffCommand*> Match(ScriptAction::Target target, const std::string& name);
  /// Applies start / stop / restart to the matched commands; returns how many.
  int Apply(ScriptAction::Kind kind, ScriptAction::Target target, const std::string& name);
  /// Finds a target by a name typed by a user: "everything", a command id, else a group path.
  /// Returns false if nothing matches.
  bool ResolveName(const std::string& name, ScriptAction::Target* target) const;

  /// True if every matched command meets `wait` (kRunning: Running or Stopped; kStopped:
  /// Stopped). Vacuously true for no match.
  bool Meets(ScriptAction::Target target, const std::string& name, WaitStatus wait);

  /// Orders for every deputy heard from (empty for an observer). Clears the dirty flag.
  std::vector<procman_lcm::orders_t> MakeOrders(int64_t now_wall_us);
  /// True if something changed since the last MakeOrders (orders should go out now).
  bool dirty() const { return dirty_; }

  /// Deputies heard from, with the monotonic time of their last report.
  const std::map<std::string, int64_t>& deputies() const { return deputies_; }
  const std::vector<SheriffCommand>& commands() const { return commands_; }

  int64_t max_info_age_us = 30000000;  ///< older deputy reports are ignored

 private:
  std::vector<SheriffCommand> commands_;
  std::string sheriff_id_;
  bool observer_;
  bool dirty_ = false;
  std::map<std::string, int64_t> deputies_;
};

/// Runs one script against a SheriffCore: actions in order, waits, at least 100 ms between an
/// action that waited and the next. run_script is expanded inline (the parser rejects cycles).
class ScriptRunner {
 public:
  ScriptRunner(const Config& config, const std::string& script_name);

  /// Does what is due at monotonic time `now_us`. Returns true once the script has finished.
  bool Step(SheriffCore* core, int64_t now_us);
  bool finished() const { return done_; }
  /// Microseconds until Step has something to do (a wait that could be met any time: a
  /// short poll period).
  int64_t TimeToNextUs(int64_t now_us) const;
  /// "script NAME: action N/M ..." for progress lines; "" when nothing new happened.
  std::string TakeProgress();
  const std::string& name() const { return name_; }

  int64_t min_gap_after_wait_us = 100000;  ///< gap between a waiting action and the next

 private:
  std::string name_;
  std::vector<ScriptAction> actions_;
  std::size_t pc_ = 0;
  bool done_ = false;
  bool waiting_ = false;         // the current action was applied and waits for a status
  int64_t wait_until_us_ = 0;    // kWaitMs deadline, or the gap before the next action
  std::string progress_;
};

/// One human-readable description of an action ("start group \"drone\" wait \"running\"").
std::string DescribeAction(const ScriptAction& a);

}  // namespace evp::procman
