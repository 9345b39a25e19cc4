#pragma once
/// Publishes a node's health (node_status_t on STATUS) about once a second: the bus counters,
/// the node's own counters, the latest notable event and recent command acknowledgements.

#include <deque>
#include <mutex>
#include <string>

#include "evp/cmd_ack_t.hpp"
#include "evp/common/counters.h"
#include "evp/node_status_t.hpp"
#include "evp/transport/bus.h"

namespace evp::transport {

/// See the file comment. Any thread may call any method.
class StatusReporter {
 public:
  /// `node` is the process name ("evp-slam"); `period_us` the publication period.
  StatusReporter(Bus* bus, std::string node, int64_t period_us = 1000000);

  /// The node's own counters (published beside the bus's).
  Counters& counters() { return counters_; }

  /// Records a notable event; `level` is node_status_t::LEVEL_*. Logged too.
  void Event(int8_t level, const std::string& message);

  /// Records an acknowledgement of a mission command (kept: the newest `kMaxAcks`).
  void Ack(int64_t command_id, bool accepted, const std::string& reason);

  /// Publishes if the period has passed since the last publication. Call it from a loop.
  void MaybePublish();

  /// Publishes now.
  void Publish();

  /// The message Publish() would send now (for tests and for nodes embedding it).
  evp::node_status_t Build();

  static constexpr std::size_t kMaxAcks = 16;

 private:
  Bus* bus_;
  std::string node_;
  int64_t period_us_;
  Counters counters_;
  std::mutex mutex_;
  int64_t seq_ = 0;
  int64_t last_publish_us_ = 0;
  int8_t level_ = evp::node_status_t::LEVEL_OK;
  std::string message_;
  std::deque<evp::cmd_ack_t> acks_;
};

}  // namespace evp::transport
