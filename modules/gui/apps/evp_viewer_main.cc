// evp-viewer: the base-station viewer (3D scene, plots, link events, keyboard commands).
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "evp/common/log.h"
#include "evp/common/stop_token.h"
#include "evp/gui/viewer_app.h"

namespace {

constexpr const char* kUsage =
    "usage: evp-viewer [--config FILE.yaml] [--vehicle-id ID] [--lcm-url URL]\n"
    "                  [--headless-snapshot OUT.png --after SECONDS] [--log-level LEVEL]\n"
    "Keys in the window: s start, p pause, r resume, e/d enable/disable visual position,\n"
    "l land, x reset SLAM, f fit the 3D view.\n";

struct Args {
  std::string config, vehicle_id, lcm_url, snapshot, log_level = "info";
  bool has_vehicle_id = false, has_lcm_url = false;
  double after_s = -1.0;
};

Args Parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw evp::ConfigError(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--config") {
      a.config = value();
    } else if (arg == "--vehicle-id") {
      a.vehicle_id = value();
      a.has_vehicle_id = true;
    } else if (arg == "--lcm-url") {
      a.lcm_url = value();
      a.has_lcm_url = true;
    } else if (arg == "--headless-snapshot") {
      a.snapshot = value();
    } else if (arg == "--after") {
      const std::string v = value();
      char* end = nullptr;
      a.after_s = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(a.after_s >= 0)) {
        throw evp::ConfigError("--after needs a number of seconds >= 0, got '" + v + "'");
      }
    } else if (arg == "--log-level") {
      a.log_level = value();
    } else if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      std::exit(0);
    } else {
      throw evp::ConfigError("unknown argument '" + arg + "'");
    }
  }
  if (a.after_s >= 0 && a.snapshot.empty()) {
    throw evp::ConfigError("--after is only meaningful with --headless-snapshot");
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = Parse(argc, argv);
    evp::InitLogging("evp-viewer", args.log_level);
    evp::gui::ViewerOptions options;
    if (!args.config.empty()) {
      options = evp::LoadOptionsFile<evp::gui::ViewerOptions>(args.config);
    }
    if (args.has_vehicle_id) options.transport.vehicle_id = args.vehicle_id;
    if (args.has_lcm_url) options.transport.lcm_url = args.lcm_url;
    options.Check();
    std::cout << "# evp-viewer effective configuration\n"
              << evp::OptionsToYaml(options) << std::endl;
    const evp::StopToken stop = evp::InstallShutdownHandlers();
    if (!args.snapshot.empty()) {
      evp::gui::ViewerApp app(options);
      return app.RunSnapshot(stop, args.snapshot, args.after_s < 0 ? 5.0 : args.after_s);
    }
    int rc = 0;
    {
      evp::gui::ViewerApp app(options);
      rc = app.RunWindow(stop);
    }
    // MRPT's wx GUI thread outlives main: its static shutdown at exit races that thread's request
    // queue (seen under load: "double free or corruption" in WxSubsystem::popPendingWxRequest on
    // the wx thread while ~CAuxWxSubsystemShutdowner ran in __cxa_finalize). The window is closed
    // and everything of ours is destroyed: flush and leave without the libraries' static
    // destructors.
    spdlog::shutdown();
    std::fflush(nullptr);
    std::_Exit(rc);
  } catch (const evp::ConfigError& e) {
    std::cerr << "evp-viewer: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "evp-viewer: " << e.what() << "\n";
    return 1;
  }
}
