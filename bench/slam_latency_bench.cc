// End-to-end latency of the SLAM process over LCM: listens to IMAGE (as evp-camera publishes
// it), POSE and SLAM_STATUS (as evp-slam publishes them) and pairs each POSE with its IMAGE by
// the capture time (header.utime). Latency = POSE received - IMAGE received, both on this
// listener's wall clock (the IMAGE -> POSE path: transport to evp-slam, queue, decode,
// tracking, transport back); also POSE received - capture stamp (with evp-camera
// --timestamps wall: the camera's encoding included). Images without a POSE are dropped.
// Ends when no message came for --idle-s after the first image (or after --max-s, or SIGINT),
// prints the figures and writes them as JSON. A benchmark tool: it never fails on slow
// figures; exit 1 only when nothing was received.
//
//   evp_slam_latency_bench [--url URL] [--idle-s S] [--max-s S] [--json OUT] [--vehicle-id ID]
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "evp/common/stats.h"
#include "evp/common/time.h"
#include "evp/image_t.hpp"
#include "evp/pose_t.hpp"
#include "evp/slam_status_t.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

struct Listener {
  std::map<int64_t, int64_t> image_rx_us;  // capture utime -> receive wall time
  std::vector<double> latency_ms, capture_latency_ms, processing_ms;
  int64_t images = 0, poses = 0, poses_unmatched = 0, poses_tracked = 0, undecodable = 0;
  int64_t status_dropped = 0, status_rejected = 0, statuses = 0;
  int64_t first_rx_us = 0, last_rx_us = 0;

  void Touch(int64_t now) {
    if (first_rx_us == 0) first_rx_us = now;
    last_rx_us = now;
  }
  void OnImage(const lcm::ReceiveBuffer* rb, const std::string&) {
    const int64_t now = evp::WallTimeUs();
    evp::image_t m;
    if (m.decode(rb->data, 0, rb->data_size) != static_cast<int>(rb->data_size)) {
      ++undecodable;
      return;
    }
    Touch(now);
    ++images;
    image_rx_us[m.header.utime] = now;
  }
  void OnPose(const lcm::ReceiveBuffer* rb, const std::string&) {
    const int64_t now = evp::WallTimeUs();
    evp::pose_t m;
    if (m.decode(rb->data, 0, rb->data_size) != static_cast<int>(rb->data_size)) {
      ++undecodable;
      return;
    }
    Touch(now);
    ++poses;
    if (m.tracking_state == evp::pose_t::STATE_OK ||
        m.tracking_state == evp::pose_t::STATE_RELOCALIZED) {
      ++poses_tracked;
    }
    processing_ms.push_back(m.processing_ms);
    capture_latency_ms.push_back((now - m.header.utime) * 1e-3);
    const auto it = image_rx_us.find(m.header.utime);
    if (it == image_rx_us.end()) {
      ++poses_unmatched;
      return;
    }
    latency_ms.push_back((now - it->second) * 1e-3);
  }
  void OnStatus(const lcm::ReceiveBuffer* rb, const std::string&) {
    evp::slam_status_t m;
    if (m.decode(rb->data, 0, rb->data_size) != static_cast<int>(rb->data_size)) {
      ++undecodable;
      return;
    }
    ++statuses;
    status_dropped = std::max(status_dropped, m.images_dropped);
    status_rejected = std::max(status_rejected, m.images_rejected);
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304", json, vehicle;
  double idle_s = 5, max_s = 3600;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "evp_slam_latency_bench: %s needs a value\n", a.c_str());
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--url") url = v;
    else if (a == "--idle-s") idle_s = std::stod(v);
    else if (a == "--max-s") max_s = std::stod(v);
    else if (a == "--json") json = v;
    else if (a == "--vehicle-id") vehicle = v;
    else {
      std::fprintf(stderr,
                   "usage: evp_slam_latency_bench [--url URL] [--idle-s S] [--max-s S] "
                   "[--json OUT] [--vehicle-id ID]\n");
      return 2;
    }
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::fprintf(stderr, "evp_slam_latency_bench: cannot open %s\n", url.c_str());
    return 1;
  }
  const std::string suffix = vehicle.empty() ? "" : "/" + vehicle;
  Listener l;
  lcm.subscribe("IMAGE" + suffix, &Listener::OnImage, &l)->setQueueCapacity(1000);
  lcm.subscribe("POSE" + suffix, &Listener::OnPose, &l)->setQueueCapacity(1000);
  lcm.subscribe("SLAM_STATUS" + suffix, &Listener::OnStatus, &l)->setQueueCapacity(1000);
  std::printf("evp_slam_latency_bench: listening on %s\n", url.c_str());
  std::fflush(stdout);
  const int64_t start = evp::WallTimeUs();
  while (!g_stop) {
    lcm.handleTimeout(100);
    const int64_t now = evp::WallTimeUs();
    if (now - start > max_s * 1e6) break;
    if (l.first_rx_us != 0 && now - l.last_rx_us > idle_s * 1e6) break;
  }
  const int64_t matched = static_cast<int64_t>(l.latency_ms.size());
  const int64_t dropped = l.images - matched;
  const double span_s = (l.last_rx_us - l.first_rx_us) * 1e-6;
  char line[1024];
  std::snprintf(line, sizeof(line),
                "images %lld, poses %lld (tracked %lld), matched %lld, dropped %lld (%.2f%%; "
                "evp-slam reports %lld dropped, %lld rejected), IMAGE->POSE latency ms: median "
                "%.1f p90 %.1f p99 %.1f max %.1f; capture->POSE median %.1f p99 %.1f; evp-slam "
                "processing ms median %.1f p99 %.1f; over %.1f s (%.1f images/s)",
                static_cast<long long>(l.images), static_cast<long long>(l.poses),
                static_cast<long long>(l.poses_tracked), static_cast<long long>(matched),
                static_cast<long long>(dropped), l.images ? 100.0 * dropped / l.images : 0.0,
                static_cast<long long>(l.status_dropped), static_cast<long long>(l.status_rejected),
                evp::Percentile(l.latency_ms, 0.5), evp::Percentile(l.latency_ms, 0.9),
                evp::Percentile(l.latency_ms, 0.99),
                l.latency_ms.empty() ? 0.0 : *std::max_element(l.latency_ms.begin(), l.latency_ms.end()),
                evp::Percentile(l.capture_latency_ms, 0.5), evp::Percentile(l.capture_latency_ms, 0.99),
                evp::Percentile(l.processing_ms, 0.5), evp::Percentile(l.processing_ms, 0.99), span_s,
                span_s > 0 ? l.images / span_s : 0.0);
  std::printf("evp_slam_latency_bench: %s\n", line);
  if (!json.empty()) {
    std::ofstream out(json);
    out << "{\n  \"images\": " << l.images << ",\n  \"poses\": " << l.poses
        << ",\n  \"poses_tracked\": " << l.poses_tracked << ",\n  \"matched\": " << matched
        << ",\n  \"dropped\": " << dropped << ",\n  \"slam_reported_dropped\": " << l.status_dropped
        << ",\n  \"slam_reported_rejected\": " << l.status_rejected
        << ",\n  \"undecodable\": " << l.undecodable
        << ",\n  \"latency_ms_median\": " << evp::Percentile(l.latency_ms, 0.5)
        << ",\n  \"latency_ms_p90\": " << evp::Percentile(l.latency_ms, 0.9)
        << ",\n  \"latency_ms_p99\": " << evp::Percentile(l.latency_ms, 0.99)
        << ",\n  \"latency_ms_max\": "
        << (l.latency_ms.empty() ? 0.0 : *std::max_element(l.latency_ms.begin(), l.latency_ms.end()))
        << ",\n  \"capture_latency_ms_median\": " << evp::Percentile(l.capture_latency_ms, 0.5)
        << ",\n  \"capture_latency_ms_p99\": " << evp::Percentile(l.capture_latency_ms, 0.99)
        << ",\n  \"processing_ms_median\": " << evp::Percentile(l.processing_ms, 0.5)
        << ",\n  \"processing_ms_p99\": " << evp::Percentile(l.processing_ms, 0.99)
        << ",\n  \"span_s\": " << span_s << "\n}\n";
  }
  return l.images > 0 ? 0 : 1;
}
