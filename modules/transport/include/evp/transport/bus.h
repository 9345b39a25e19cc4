#pragma once
/// Typed LCM publish/subscribe with decoding checks, validation and reject counters.
///
///   evp::transport::Bus bus(options);                 // throws TransportError if LCM fails
///   bus.Subscribe<evp::image_t>(evp::channels::kImage,
///       [&](const evp::image_t& img, const evp::transport::RxInfo& rx) { ... });
///   bus.Publish(evp::channels::kPose, pose);          // vehicle suffix applied here
///   bus.SpinUntil(stop);                              // handles messages until stop
///
/// Every received message is decoded with a size check, then validated (Validate() overloads in
/// validate.h: consistent sizes, no NaN, header time not going backwards beyond a bound). A
/// message that fails is dropped and counted under "rx.<CHANNEL>.rejected.<reason>"; accepted
/// ones under "rx.<CHANNEL>.ok". Callbacks never let an exception escape into LCM: an exception
/// is caught, counted as "rx.<CHANNEL>.handler_error" and logged (rate-limited).
///
/// Threading: Subscribe/Publish may be called from any thread; Handle*/Spin* from one thread
/// only (callbacks run on it).

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "evp/common/channels.h"
#include "evp/common/counters.h"
#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/common/time.h"
#include "evp/transport/validate.h"

namespace evp::transport {

/// LCM could not be created or failed at run time.
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How a process reaches the bus.
struct TransportOptions {
  /// LCM URL; "" = $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0.
  std::string lcm_url = "";
  /// Socket receive buffer requested for udpm URLs, bytes (image messages need MiBs).
  int recv_buf_bytes = 4194304;
  /// Vehicle this process serves; "" = the default vehicle (bare channel names).
  std::string vehicle_id = "";
  /// A message whose header.utime is older than the newest on its channel by more than this is
  /// rejected as "time_backwards", microseconds.
  int64_t max_time_backwards_us = 1000000;

  template <class V>
  void Fields(V& v) {
    v("lcm_url", lcm_url, "");
    v("recv_buf_bytes", recv_buf_bytes, "bytes");
    v("vehicle_id", vehicle_id, "");
    v("max_time_backwards_us", max_time_backwards_us, "us");
  }
  void Check() const;
};

/// The URL a process opens: options.lcm_url or $LCM_DEFAULT_URL or the LCM default, with
/// recv_buf_size added to udpm URLs that do not set it.
std::string MakeLcmUrl(const TransportOptions& options);

/// Metadata of a received message.
struct RxInfo {
  std::string channel;  ///< full channel name (with vehicle suffix)
  int64_t recv_utime;   ///< LCM receive time, microseconds since the epoch
  int64_t size_bytes;   ///< encoded size
};

/// One LCM instance with typed, validated subscriptions. See the file comment.
class Bus {
 public:
  explicit Bus(const TransportOptions& options);
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;
  ~Bus();

  /// The full channel name for `base` on this process's vehicle.
  std::string Channel(const std::string& base) const {
    return channels::ForVehicle(base, options_.vehicle_id);
  }

  /// Encodes and publishes `msg` on Channel(base). Returns false (and counts
  /// "tx.<CHANNEL>.error") if LCM refused it.
  template <class T>
  bool Publish(const std::string& base, const T& msg) {
    return PublishOnChannel(Channel(base), msg);
  }

  /// Publishes on an exact channel name (no vehicle suffix).
  template <class T>
  bool PublishOnChannel(const std::string& channel, const T& msg) {
    const int size = msg.getEncodedSize();
    std::vector<uint8_t> buf(static_cast<std::size_t>(size));
    if (msg.encode(buf.data(), 0, size) != size || lcm_->publish(channel, buf.data(), size) != 0) {
      counters_.Add("tx." + channel + ".error");
      return false;
    }
    counters_.Add("tx." + channel + ".ok");
    return true;
  }

  /// Subscribes `callback` to Channel(base) (exact name, not a regex). `queue_capacity` is
  /// LCM's per-subscription queue (messages beyond it are dropped by LCM while the handler
  /// thread is busy).
  template <class T>
  void Subscribe(const std::string& base, std::function<void(const T&, const RxInfo&)> callback,
                 int queue_capacity = 30) {
    SubscribeOnChannel<T>(Channel(base), std::move(callback), queue_capacity);
  }

  /// Subscribes on an exact channel name (no vehicle suffix).
  template <class T>
  void SubscribeOnChannel(const std::string& channel,
                          std::function<void(const T&, const RxInfo&)> callback,
                          int queue_capacity = 30) {
    auto handler = std::make_unique<TypedHandler<T>>(this, std::move(callback));
    lcm::Subscription* sub =
        lcm_->subscribe(RegexEscape(channel), &TypedHandler<T>::Handle, handler.get());
    if (sub == nullptr) throw TransportError("cannot subscribe to " + channel);
    sub->setQueueCapacity(queue_capacity);
    std::lock_guard<std::mutex> lock(mutex_);
    handlers_.push_back(std::move(handler));
  }

  /// Handles messages for up to `timeout_ms`. Returns >0 if a message was handled, 0 on
  /// timeout, <0 on an LCM error (counted as "lcm.error").
  int HandleFor(int timeout_ms);

  /// Handles messages until `stop` is requested, waking at least every `poll_ms`.
  void SpinUntil(const StopToken& stop, int poll_ms = 100);

  /// Counters of this bus: rx.*, tx.*, lcm.*.
  Counters& counters() { return counters_; }
  const TransportOptions& options() const { return options_; }
  const std::string& url() const { return url_; }
  /// The underlying LCM object (for tools that need the raw API, e.g. logging).
  lcm::LCM& lcm() { return *lcm_; }

 private:
  struct HandlerBase {
    virtual ~HandlerBase() = default;
  };

  template <class T>
  struct TypedHandler : HandlerBase {
    TypedHandler(Bus* bus, std::function<void(const T&, const RxInfo&)> cb)
        : bus(bus), callback(std::move(cb)) {}
    void Handle(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
      bus->Dispatch<T>(rbuf, channel, callback);
    }
    Bus* bus;
    std::function<void(const T&, const RxInfo&)> callback;
  };

  template <class T>
  void Dispatch(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                const std::function<void(const T&, const RxInfo&)>& callback) {
    T msg;
    int decoded = -1;
    try {
      decoded = msg.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size));
    } catch (...) {
      decoded = -1;
    }
    if (decoded < 0) return Reject(channel, "undecodable");
    if (decoded != static_cast<int>(rbuf->data_size)) return Reject(channel, "bad_size");
    if (std::optional<std::string> why = Validate(msg)) return Reject(channel, *why);
    if constexpr (HasHeader<T>::value) {
      if (!CheckTimeOrder(channel, msg.header.utime)) return Reject(channel, "time_backwards");
    }
    counters_.Add("rx." + channel + ".ok");
    try {
      callback(msg, RxInfo{channel, rbuf->recv_utime, static_cast<int64_t>(rbuf->data_size)});
    } catch (const std::exception& e) {
      HandlerError(channel, e.what());
    } catch (...) {
      HandlerError(channel, "unknown exception");
    }
  }

  template <class T, class = void>
  struct HasHeader : std::false_type {};
  template <class T>
  struct HasHeader<T, std::void_t<decltype(std::declval<T&>().header.utime)>> : std::true_type {};

  void Reject(const std::string& channel, const std::string& reason);
  void HandlerError(const std::string& channel, const std::string& what);
  bool CheckTimeOrder(const std::string& channel, int64_t utime);
  static std::string RegexEscape(const std::string& s);

  TransportOptions options_;
  std::string url_;
  std::unique_ptr<lcm::LCM> lcm_;
  Counters counters_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<HandlerBase>> handlers_;
  std::map<std::string, int64_t> newest_utime_;  // guarded by mutex_
  RateLimiter reject_log_limiter_{2000000};
};

}  // namespace evp::transport
