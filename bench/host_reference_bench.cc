// Host speed reference: how fast this machine runs the SLAM's heaviest per-frame step today.
// ORB extraction (the tracking thread's largest cost) of one generated 640x380 ground image
// with 1000 features, repeated on one thread; prints the median and p90 of the thread's CPU
// time and of the wall time per extraction. bench/run-all runs it before and after the suite,
// so figures measured on different days (or on a loaded shared machine) can be compared: on a
// host twice as slow per CPU-second every tracking time doubles. A benchmark tool: it never
// fails on slow figures; exit 1 only when extraction fails, 2 on a bad command line.
//
//   evp_host_reference_bench [--runs N (200)] [--json OUT]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "evp/common/stats.h"
#include "evp/common/time.h"
#include "evp/render/procedural_texture.h"
#include "evp/slam/feature/orb_extractor.h"

namespace {

constexpr int kWidthPx = 640;
constexpr int kHeightPx = 380;
constexpr int kFeatures = 1000;
constexpr int kWarmupRuns = 5;
constexpr uint64_t kTextureSeed = 7;

}  // namespace

int main(int argc, char** argv) {
  int runs = 200;
  std::string json;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--runs" && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
    } else if (k == "--json" && i + 1 < argc) {
      json = argv[++i];
    } else {
      std::fprintf(stderr, "usage: evp_host_reference_bench [--runs N (200)] [--json OUT]\n");
      return 2;
    }
  }
  if (runs < 1) {
    std::fprintf(stderr, "evp_host_reference_bench: --runs must be >= 1\n");
    return 2;
  }
  evp::render::ProceduralTextureOptions texture;
  texture.size_px = 1024;
  texture.seed = kTextureSeed;
  const cv::Mat image =
      evp::render::MakeProceduralTexture(texture, false)(cv::Rect(0, 0, kWidthPx, kHeightPx)).clone();
  evp::slam::OrbOptions orb;
  orb.num_features = kFeatures;
  evp::slam::OrbExtractor extractor(orb);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  std::string error;
  std::vector<double> cpu_ms, wall_ms;
  for (int i = 0; i < kWarmupRuns + runs; ++i) {
    const double c0 = evp::ThreadCpuMs();
    const auto w0 = std::chrono::steady_clock::now();
    if (!extractor.Extract(image, &keypoints, &descriptors, &error)) {
      std::fprintf(stderr, "evp_host_reference_bench: extraction failed: %s\n", error.c_str());
      return 1;
    }
    if (i < kWarmupRuns) continue;
    cpu_ms.push_back(evp::ThreadCpuMs() - c0);
    wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
  }
  const double cpu_med = evp::Percentile(cpu_ms, 0.5), cpu_p90 = evp::Percentile(cpu_ms, 0.9);
  const double wall_med = evp::Percentile(wall_ms, 0.5), wall_p90 = evp::Percentile(wall_ms, 0.9);
  std::printf(
      "host_reference: ORB extraction %dx%d, %d features requested, %zu found, %d runs: CPU ms "
      "median %.2f p90 %.2f, wall ms median %.2f p90 %.2f\n",
      kWidthPx, kHeightPx, kFeatures, keypoints.size(), runs, cpu_med, cpu_p90, wall_med, wall_p90);
  if (!json.empty()) {
    std::ofstream out(json);
    out << "{\"what\": \"ORB extraction " << kWidthPx << "x" << kHeightPx << ", " << kFeatures
        << " features\", \"keypoints\": " << keypoints.size() << ", \"runs\": " << runs
        << ", \"cpu_ms_median\": " << cpu_med << ", \"cpu_ms_p90\": " << cpu_p90
        << ", \"wall_ms_median\": " << wall_med << ", \"wall_ms_p90\": " << wall_p90 << "}\n";
    if (!out) {
      std::fprintf(stderr, "evp_host_reference_bench: cannot write %s\n", json.c_str());
      return 1;
    }
  }
  return 0;
}
