// LCM loopback latency of an image message through evp::transport::Bus: one Bus publishes
// 640x380 JPEG images (header.utime = send time), another Bus in the same process receives,
// decodes and validates them; latency = receive callback time - send time. Prints median,
// p90, p99, max and losses. Run it inside a private network namespace for udpm
// (bench/camera_bench.sh does).
//
//   evp_lcm_latency_bench [--url URL] [--count N] [--rate HZ] [--colour gray|bgr]
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "evp/camera/camera_node.h"
#include "evp/camera/pipeline.h"
#include "evp/common/channels.h"
#include "evp/common/time.h"
#include "evp/transport/bus.h"

int main(int argc, char** argv) {
  using namespace evp;
  std::string url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
  int count = 300;
  double rate = 30;
  std::string colour = "gray";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--url") url = v;
    else if (a == "--count") count = std::stoi(v);
    else if (a == "--rate") rate = std::stod(v);
    else if (a == "--colour") colour = v;
    else {
      std::fprintf(stderr, "usage: evp_lcm_latency_bench [--url URL] [--count N] [--rate HZ] [--colour gray|bgr]\n");
      return 2;
    }
  }
  // A textured 640x380 image, JPEG q90 like the camera publishes.
  cv::Mat img(380, 640, CV_8UC3);
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
  camera::ImageOptions io;
  io.colour = colour;
  camera::ImagePipeline pipeline(io);
  camera::EncodedImage enc;
  std::string err;
  if (!pipeline.Process(img, &enc, &err)) return 1;
  evp::image_t msg;
  camera::FillImageMessage(enc, &msg);
  msg.header.frame_id = "camera";

  transport::TransportOptions to;
  to.lcm_url = url;
  transport::Bus rx(to), tx(to);
  std::mutex mutex;
  std::vector<double> latency_ms;
  std::atomic<int64_t> received{0};
  rx.Subscribe<evp::image_t>(
      channels::kImage,
      [&](const evp::image_t& m, const transport::RxInfo&) {
        const double ms = static_cast<double>(WallTimeUs() - m.header.utime) / 1000.0;
        std::lock_guard<std::mutex> l(mutex);
        latency_ms.push_back(ms);
        ++received;
      },
      1000);
  StopToken stop;
  std::thread spinner([&] { rx.SpinUntil(stop, 10); });
  const int64_t period_us = rate > 0 ? static_cast<int64_t>(1e6 / rate) : 0;
  int64_t next = MonotonicUs();
  for (int i = 0; i < count; ++i) {
    if (period_us > 0) {
      next += period_us;
      const int64_t wait = next - MonotonicUs();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::microseconds(wait));  // pacing, not waiting for a condition
    }
    msg.header.seq = i;
    msg.header.utime = WallTimeUs();
    tx.Publish(channels::kImage, msg);
  }
  stop.WaitFor(std::chrono::milliseconds(500));  // let the last messages arrive
  stop.RequestStop();
  spinner.join();
  std::vector<double> v;
  {
    std::lock_guard<std::mutex> l(mutex);
    v = latency_ms;
  }
  std::sort(v.begin(), v.end());
  auto pct = [&](double p) { return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))]; };
  std::printf("latency %s %dx%d JPEG %d bytes, %d sent at %.0f Hz, %zu received: median %.3f ms, p90 %.3f ms, p99 %.3f ms, max %.3f ms\n",
              colour.c_str(), msg.width, msg.height, msg.size, count, rate, v.size(), pct(0.5), pct(0.9), pct(0.99),
              v.empty() ? 0.0 : v.back());
  return 0;
}
