#pragma once
/// The deputy node: DeputyCore on the procman LCM channels (discovery and duplicate-id check,
/// orders, 1 Hz info, output, clean shutdown).

#include <cstdint>
#include <string>

#include "evp/common/stop_token.h"
#include "evp/procman/deputy_core.h"

namespace evp::procman {

/// Deputy options (command line of evp-deputy).
struct DeputyOptions {
  std::string id;                        ///< deputy id; "" = host name
  std::string lcm_url;                   ///< "" = $LCM_DEFAULT_URL or LCM's default
  int64_t discovery_us = 500000;         ///< duplicate-id check at start-up, microseconds
  int64_t discovery_period_us = 200000;  ///< PM_DISCOVER period during it, microseconds
  int64_t info_period_us = 1000000;      ///< PM_INFO period, microseconds
  int64_t shutdown_kill_after_us = 1000000;  ///< SIGKILL what is left this long after a signal
  DeputyCoreOptions core;                ///< core.deputy_id is set from `id`
};

/// Exit codes of the deputy.
inline constexpr int kDeputyExitOk = 0;
inline constexpr int kDeputyExitError = 1;      ///< OS or network error
inline constexpr int kDeputyExitDuplicate = 2;  ///< another deputy has this id

/// Runs a deputy until `stop` (then stops every command, SIGKILLs what is left after
/// shutdown_kill_after_us) and returns an exit code. `stop_fd` (may be -1) is polled as a
/// wake-up when it becomes readable (evp::ShutdownFd()). Call from one thread.
int RunDeputy(DeputyOptions options, const StopToken& stop, int stop_fd);

}  // namespace evp::procman
