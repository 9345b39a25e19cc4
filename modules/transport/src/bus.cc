#include "evp/transport/bus.h"

#include <cstdlib>

#include "evp/common/options.h"

namespace evp::transport {

void TransportOptions::Check() const {
  EVP_CONFIG_CHECK(recv_buf_bytes >= 65536, "recv_buf_bytes must be >= 65536");
  EVP_CONFIG_CHECK(max_time_backwards_us >= 0, "max_time_backwards_us must be >= 0");
  EVP_CONFIG_CHECK(vehicle_id.find_first_of(" /\t\n.*+?[]()|\\^$") == std::string::npos,
                   "vehicle_id must not contain spaces, '/' or regex characters");
}

std::string MakeLcmUrl(const TransportOptions& options) {
  std::string url = options.lcm_url;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = (env && *env) ? env : "udpm://239.255.76.67:7667?ttl=0";
  }
  if (url.rfind("udpm://", 0) == 0 && url.find("recv_buf_size=") == std::string::npos) {
    url += (url.find('?') == std::string::npos ? "?" : "&");
    url += "recv_buf_size=" + std::to_string(options.recv_buf_bytes);
  }
  return url;
}

Bus::Bus(const TransportOptions& options) : options_(options), url_(MakeLcmUrl(options)) {
  options_.Check();
  lcm_ = std::make_unique<lcm::LCM>(url_);
  if (!lcm_->good()) {
    throw TransportError("cannot open LCM at '" + url_ +
                         "' (for udpm: is there a multicast route? see docs/transport.md)");
  }
}

Bus::~Bus() = default;

int Bus::HandleFor(int timeout_ms) {
  const int r = lcm_->handleTimeout(timeout_ms);
  if (r < 0) counters_.Add("lcm.error");
  return r;
}

void Bus::SpinUntil(const StopToken& stop, int poll_ms) {
  while (!stop.StopRequested()) {
    if (HandleFor(poll_ms) < 0) {
      // An LCM error (socket gone): back off instead of spinning, but keep serving stop.
      stop.WaitFor(std::chrono::milliseconds(poll_ms));
    }
  }
}

void Bus::Reject(const std::string& channel, const std::string& reason) {
  counters_.Add("rx." + channel + ".rejected." + reason);
  int64_t suppressed = 0;
  std::lock_guard<std::mutex> lock(mutex_);
  if (reject_log_limiter_.Allow(&suppressed)) {
    spdlog::warn("rejected a message on {}: {} ({} similar messages suppressed)", channel, reason,
                 suppressed);
  }
}

void Bus::HandlerError(const std::string& channel, const std::string& what) {
  counters_.Add("rx." + channel + ".handler_error");
  int64_t suppressed = 0;
  std::lock_guard<std::mutex> lock(mutex_);
  if (reject_log_limiter_.Allow(&suppressed)) {
    spdlog::error("handler for {} failed: {} ({} similar suppressed)", channel, what, suppressed);
  }
}

bool Bus::CheckTimeOrder(const std::string& channel, int64_t utime) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto [it, inserted] = newest_utime_.try_emplace(channel, utime);
  if (inserted) return true;
  if (utime + options_.max_time_backwards_us < it->second) return false;
  if (utime > it->second) it->second = utime;
  return true;
}

std::string Bus::RegexEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (std::string(".^$|()[]{}*+?\\").find(c) != std::string::npos) out += '\\';
    out += c;
  }
  return out;
}

}  // namespace evp::transport
