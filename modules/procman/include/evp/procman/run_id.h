#pragma once
/// The run-id rules of procman as pure functions (../shared/specs/procman.md): what a deputy
/// does with one order, how the sheriff changes desired run ids, and the sheriff's status
/// strings. No I/O, no clock.

#include <cstdint>
#include <string>

namespace evp::procman {

/// What the deputy does with one command after reading its order.
enum class OrderAction { kNone, kStart, kStop };

struct OrderDecision {
  OrderAction action = OrderAction::kNone;
  int32_t actual_runid = 0;  ///< the deputy's actual run id afterwards
};

/// The deputy rule: `running` is whether the command's process is alive.
///   stopped && actual != desired && !force_quit -> start, actual = desired
///   running && (force_quit || (desired != actual && desired != 0)) -> stop
///   desired != 0 -> actual = desired
OrderDecision DecideOrder(bool running, int32_t actual_runid, int32_t desired_runid,
                          bool force_quit);

/// The run id after `id`: +1, wrapping to 1 after INT32_MAX (2^31 - 1).
int32_t NextRunId(int32_t id);

/// The sheriff's wish for one command, and what it last heard from the deputy.
struct SheriffCmdState {
  int32_t desired_runid = 0;
  bool force_quit = false;
  bool removing = false;      ///< removed from the config, waiting for the deputy to drop it
  bool reported = false;      ///< the deputy has reported this command
  int32_t pid = 0;            ///< as reported (0 = not running)
  int32_t actual_runid = 0;   ///< as reported
  int32_t exit_code = 0;      ///< raw waitpid status, as reported
};

/// Sheriff "start": +1 to desired_runid only if the command is not already running or about
/// to start (a start already sent), and clear force_quit.
void SheriffStart(SheriffCmdState* s);
/// Sheriff "restart": always +1, clear force_quit.
void SheriffRestart(SheriffCmdState* s);
/// Sheriff "stop": set force_quit.
void SheriffStop(SheriffCmdState* s);

/// Applies a deputy report (pid, actual run id, exit code) to the sheriff's state, with the
/// adoption rule (desired 0 and a non-zero actual run id: take the deputy's run id; a stopped
/// adopted command gets force_quit so it is not started again) and the completion rule (a
/// command that finished without auto_respawn gets force_quit).
void SheriffApplyReport(SheriffCmdState* s, int32_t pid, int32_t actual_runid, int32_t exit_code,
                        bool auto_respawn);

/// The status strings of the real sheriff.
inline constexpr const char* kStatusStarting = "Starting (Command Sent)";
inline constexpr const char* kStatusRestarting = "Restarting (Command Sent)";
inline constexpr const char* kStatusRunning = "Running";
inline constexpr const char* kStatusStopping = "Stopping (Command Sent)";
inline constexpr const char* kStatusRemoving = "Removing (Command Sent)";
inline constexpr const char* kStatusStoppedOk = "Stopped (OK)";
inline constexpr const char* kStatusStoppedError = "Stopped (Error)";

/// The status string of a command.
std::string StatusString(const SheriffCmdState& s);

/// True for "Stopped (OK)" and "Stopped (Error)".
bool IsStoppedStatus(const std::string& status);

}  // namespace evp::procman
