#pragma once
/// Logging: spdlog, one stderr logger per process, and a rate limiter for repeated events.

#include <spdlog/spdlog.h>

#include <cstdint>
#include <string>

namespace evp {

/// Sets up the process logger: "[time] [name] [level] message" on stderr. `level` is
/// trace|debug|info|warn|error; an unknown level throws ConfigError.
void InitLogging(const std::string& process_name, const std::string& level = "info");

/// Lets an event through at most once per `period_us`, counting what it suppressed.
/// For logging bad input without flooding. Not thread-safe: one per thread or guarded.
class RateLimiter {
 public:
  explicit RateLimiter(int64_t period_us = 1000000) : period_us_(period_us) {}
  /// True if the event may be logged now; `suppressed` gets how many were held back since.
  bool Allow(int64_t* suppressed = nullptr);

 private:
  int64_t period_us_;
  int64_t last_us_ = INT64_MIN / 2;
  int64_t suppressed_ = 0;
};

}  // namespace evp
