#include "evp/procman/deputy.h"

#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "evp/common/log.h"
#include "evp/common/time.h"
#include "evp/procman/lcm_url.h"
#include "procman_lcm/discovery_t.hpp"

namespace evp::procman {

namespace {

/// Receives the procman channels for one deputy.
class DeputyNode {
 public:
  DeputyNode(DeputyOptions options, lcm::LCM* lcm)
      : options_(std::move(options)), lcm_(lcm), core_(options_.core), nonce_(getpid()) {}

  int Run(const StopToken& stop, int stop_fd) {
    lcm_->subscribe(kChannelInfo, &DeputyNode::OnInfo, this);
    lcm_->subscribe(kChannelDiscover, &DeputyNode::OnDiscover, this);
    lcm_->subscribe(kChannelOrders, &DeputyNode::OnOrders, this)->setQueueCapacity(100);
    const std::string& id = options_.core.deputy_id;
    // Discovery: is another deputy using our id?
    const int64_t t0 = MonotonicUs();
    int64_t next_discover = t0;
    while (!stop.StopRequested()) {
      const int64_t now = MonotonicUs();
      if (now - t0 >= options_.discovery_us) break;
      if (now >= next_discover) {
        procman_lcm::discovery_t d;
        d.utime = WallTimeUs();
        d.transmitter_id = id;
        d.nonce = nonce_;
        lcm_->publish(kChannelDiscover, &d);
        next_discover += options_.discovery_period_us;
      }
      if (!Step(std::min(next_discover, t0 + options_.discovery_us) - now, stop_fd)) {
        return kDeputyExitError;
      }
      if (duplicate_) {
        spdlog::error("another deputy with id '{}' is running: exiting", id);
        return kDeputyExitDuplicate;
      }
    }
    discovering_ = false;
    spdlog::info("deputy '{}' ready", id);
    PublishInfo();
    int64_t next_info = MonotonicUs() + options_.info_period_us;
    while (!stop.StopRequested()) {
      const int64_t now = MonotonicUs();
      if (now >= next_info) {
        PublishInfo();
        next_info = now + options_.info_period_us;
      }
      if (!Step(next_info - now, stop_fd)) {
        core_.StopAll(options_.shutdown_kill_after_us);
        Drain();
        return kDeputyExitError;
      }
    }
    spdlog::info("stopping every command");
    core_.StopAll(options_.shutdown_kill_after_us);
    Drain();
    return kDeputyExitOk;
  }

 private:
  // Waits for LCM, children and timers once. False on an LCM error.
  bool Step(int64_t max_wait_us, int stop_fd) {
    std::vector<pollfd> extra = {{lcm_->getFileno(), POLLIN, 0}};
    if (stop_fd >= 0) extra.push_back({stop_fd, POLLIN, 0});
    bool changed = core_.Poll(std::max<int64_t>(0, max_wait_us), &extra);
    if (extra[0].revents & POLLIN) {
      if (lcm_->handleTimeout(0) < 0) {
        spdlog::error("LCM receive failed");
        return false;
      }
    }
    if (extra[0].revents & (POLLERR | POLLNVAL)) {
      spdlog::error("LCM socket error");
      return false;
    }
    if (changed || info_due_) PublishInfo();
    while (auto out = core_.TakeOutput(WallTimeUs())) lcm_->publish(kChannelOutput, &*out);
    return true;
  }

  // After StopAll: runs until every command is gone or the kill deadline passed well.
  void Drain() {
    const int64_t deadline = MonotonicUs() + options_.shutdown_kill_after_us + 2000000;
    while (!core_.AllStopped() && MonotonicUs() < deadline) {
      if (core_.Poll(20000)) PublishInfo();
      while (auto out = core_.TakeOutput(WallTimeUs())) lcm_->publish(kChannelOutput, &*out);
    }
    PublishInfo();
    while (auto out = core_.TakeOutput(WallTimeUs(), true)) lcm_->publish(kChannelOutput, &*out);
  }

  void PublishInfo() {
    info_due_ = false;
    if (discovering_) return;
    const procman_lcm::deputy_info_t info = core_.Info(WallTimeUs());
    lcm_->publish(kChannelInfo, &info);
  }

  void OnInfo(const lcm::ReceiveBuffer*, const std::string&, const procman_lcm::deputy_info_t* m) {
    if (discovering_ && m->deputy_id == options_.core.deputy_id) duplicate_ = true;
  }

  void OnDiscover(const lcm::ReceiveBuffer*, const std::string&,
                  const procman_lcm::discovery_t* m) {
    if (discovering_) {
      if (m->transmitter_id == options_.core.deputy_id && m->nonce != nonce_) duplicate_ = true;
      return;
    }
    if (m->transmitter_id == options_.core.deputy_id && m->nonce == nonce_) return;
    info_due_ = true;
  }

  void OnOrders(const lcm::ReceiveBuffer*, const std::string&, const procman_lcm::orders_t* m) {
    if (discovering_) return;
    if (m->deputy_id != options_.core.deputy_id) return;
    if (core_.HandleOrders(*m, WallTimeUs())) info_due_ = true;
    spdlog::debug("orders from {}: {} commands", m->sheriff_id, m->ncmds);
  }

  DeputyOptions options_;
  lcm::LCM* lcm_;
  DeputyCore core_;
  const int64_t nonce_;
  bool discovering_ = true;
  bool duplicate_ = false;
  bool info_due_ = false;
};

}  // namespace

int RunDeputy(DeputyOptions options, const StopToken& stop, int stop_fd) {
  if (options.id.empty()) options.id = HostName();
  options.core.deputy_id = options.id;
  const std::string url = ProcmanLcmUrl(options.lcm_url);
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    spdlog::error("cannot open LCM at {}", url);
    return kDeputyExitError;
  }
  spdlog::info("deputy '{}' on {}", options.id, url);
  DeputyNode node(std::move(options), &lcm);
  return node.Run(stop, stop_fd);
}

}  // namespace evp::procman
