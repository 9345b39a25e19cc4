// evp-render-flight: renders an offline dataset (docs/datasets.md) from a scenario file.
//   evp-render-flight --scenario FILE --out DIR [--max-frames N] [--quiet]
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "render_flight.h"

namespace {

int Usage(const char* why) {
  std::cerr << "evp-render-flight: " << why << "\n"
            << "usage: evp-render-flight --scenario FILE --out DIR [--max-frames N] [--quiet]\n"
            << "  renders the scenario's flight into DIR: rgb.txt, rgb/, groundtruth.txt,\n"
            << "  telemetry.txt, camera.yaml, scenario.yaml (see docs/datasets.md)\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path, out_dir;
  int max_frames = -1;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--scenario") {
      const char* v = value();
      if (!v) return Usage("--scenario needs a file");
      scenario_path = v;
    } else if (a == "--out") {
      const char* v = value();
      if (!v) return Usage("--out needs a folder");
      out_dir = v;
    } else if (a == "--max-frames") {
      const char* v = value();
      char* end = nullptr;
      if (!v || (max_frames = int(std::strtol(v, &end, 10)), *end != '\0') || max_frames < 0) {
        return Usage("--max-frames needs a whole number >= 0");
      }
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--help" || a == "-h") {
      Usage("help");
      return 0;
    } else {
      return Usage(("unknown argument '" + a + "'").c_str());
    }
  }
  if (scenario_path.empty() || out_dir.empty()) return Usage("--scenario and --out are required");
  evp::InitLogging("evp-render-flight");
  try {
    const evp::render::Scenario scenario = evp::render::LoadScenario(scenario_path);
    if (!quiet) std::cout << "# effective scenario\n" << evp::OptionsToYaml(scenario) << "\n";
    const bool tty = isatty(STDERR_FILENO) && !quiet;
    const auto stats =
        evp::render::RenderFlightDataset(scenario, out_dir, max_frames, [&](int done, int total) {
          if (tty && (done % 10 == 0 || done == total)) {
            std::fprintf(stderr, "\rrendering %d/%d", done, total);
            if (done == total) std::fprintf(stderr, "\n");
          }
        });
    std::printf(
        "%s: %d frames (%.1f s, path %.1f m) and %d telemetry lines in %s\n"
        "ground: %s\nrender time per frame: median %.2f ms, mean %.2f ms, p95 %.2f ms, max %.2f "
        "ms; image write %.2f ms\n",
        scenario.name.c_str(), stats.frames, stats.flight_s, stats.path_length_m,
        stats.telemetry_lines, out_dir.c_str(), stats.ground.c_str(), stats.render_ms_median,
        stats.render_ms_mean, stats.render_ms_p95, stats.render_ms_max, stats.write_ms_mean);
    return 0;
  } catch (const evp::ConfigError& e) {
    std::cerr << "evp-render-flight: " << e.what() << "\n";
    return 1;
  }
}
