#include "evp/common/log.h"

#include <spdlog/sinks/stdout_sinks.h>

#include "evp/common/options.h"
#include "evp/common/time.h"

namespace evp {

void InitLogging(const std::string& process_name, const std::string& level) {
  auto logger = spdlog::stderr_logger_mt(process_name + "-" + std::to_string(MonotonicUs()));
  logger->set_pattern("[%H:%M:%S.%e] [" + process_name + "] [%^%l%$] %v");
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") {
    throw ConfigError("unknown log level '" + level + "' (trace|debug|info|warn|error|off)");
  }
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

bool RateLimiter::Allow(int64_t* suppressed) {
  const int64_t now = MonotonicUs();
  if (now - last_us_ >= period_us_) {
    if (suppressed) *suppressed = suppressed_;
    suppressed_ = 0;
    last_us_ = now;
    return true;
  }
  ++suppressed_;
  return false;
}

}  // namespace evp
