#pragma once
/// The sheriff node: SheriffCore on the procman LCM channels, with an optional local deputy
/// (lone ranger), a script, and a terminal status table or headless status lines.

#include <cstdint>
#include <string>

#include "evp/common/stop_token.h"

namespace evp::procman {

/// What to do when the script given on the command line has finished.
enum class OnScriptComplete { kDefault, kExit, kObserve };

/// Sheriff options (command line of evp-sheriff).
struct SheriffOptions {
  std::string config_path;
  std::string script;              ///< run this script at start-up ("" = none)
  bool lone_ranger = false;        ///< spawn a local deputy "localhost"
  bool no_gui = false;             ///< headless: status lines instead of the table
  bool observer = false;           ///< never send orders
  OnScriptComplete on_script_complete = OnScriptComplete::kDefault;  ///< default: exit if headless
  std::string lcm_url;             ///< "" = $LCM_DEFAULT_URL or LCM's default
  std::string deputy_program;      ///< for -l; "" = evp-deputy next to this program, else PATH
  int64_t listen_before_orders_us = 1500000;  ///< hear deputies and other sheriffs first
  int64_t orders_period_us = 1000000;         ///< PM_ORDERS period
};

/// Exit codes of the sheriff.
inline constexpr int kSheriffExitOk = 0;
inline constexpr int kSheriffExitError = 1;

/// Runs the sheriff until `stop`, "quit" on the terminal, or the end of the script (see
/// on_script_complete). Throws ConfigError for a bad config or script name.
/// `stop_fd` (may be -1) is polled as a wake-up (evp::ShutdownFd()). Call from one thread.
int RunSheriff(const SheriffOptions& options, const StopToken& stop, int stop_fd);

}  // namespace evp::procman
