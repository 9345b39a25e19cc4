#include "evp/transport/status_reporter.h"

#include "evp/common/channels.h"
#include "evp/common/time.h"

namespace evp::transport {

StatusReporter::StatusReporter(Bus* bus, std::string node, int64_t period_us)
    : bus_(bus), node_(std::move(node)), period_us_(period_us) {}

void StatusReporter::Event(int8_t level, const std::string& message) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    level_ = level;
    message_ = message;
  }
  if (level >= evp::node_status_t::LEVEL_ERROR) {
    spdlog::error("{}", message);
  } else if (level == evp::node_status_t::LEVEL_WARN) {
    spdlog::warn("{}", message);
  } else {
    spdlog::info("{}", message);
  }
}

void StatusReporter::Ack(int64_t command_id, bool accepted, const std::string& reason) {
  evp::cmd_ack_t ack;
  ack.command_id = command_id;
  ack.accepted = accepted;
  ack.reason = reason;
  std::lock_guard<std::mutex> lock(mutex_);
  acks_.push_back(ack);
  while (acks_.size() > kMaxAcks) acks_.pop_front();
}

void StatusReporter::MaybePublish() {
  const int64_t now = MonotonicUs();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (now - last_publish_us_ < period_us_) return;
    last_publish_us_ = now;
  }
  Publish();
}

evp::node_status_t StatusReporter::Build() {
  evp::node_status_t msg;
  msg.node = node_;
  msg.vehicle_id = bus_->options().vehicle_id;
  for (const auto* counters : {&bus_->counters(), &counters_}) {
    for (const auto& [name, value] : counters->Snapshot()) {
      evp::counter_t c;
      c.name = name;
      c.value = value;
      msg.counters.push_back(c);
    }
  }
  msg.num_counters = static_cast<int32_t>(msg.counters.size());
  std::lock_guard<std::mutex> lock(mutex_);
  msg.header.seq = seq_++;
  msg.header.utime = WallTimeUs();
  msg.header.frame_id = "";
  msg.level = level_;
  msg.message = message_;
  msg.acks.assign(acks_.begin(), acks_.end());
  msg.num_acks = static_cast<int32_t>(msg.acks.size());
  return msg;
}

void StatusReporter::Publish() { bus_->Publish(channels::kStatus, Build()); }

}  // namespace evp::transport
