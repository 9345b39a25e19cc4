// evp-slam: the base-station SLAM process. See evp/slam_node/slam_node.h.
#include <iostream>
#include <string>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/slam/system/settings.h"
#include "evp/slam_node/slam_node.h"

namespace {

constexpr const char* kUsage = R"(usage: evp-slam [options]
  --config FILE      node options (YAML: settings, threading, image_queue_capacity, transport, ...)
  --settings FILE    SLAM settings: EVP YAML or ORB-SLAM2/3 settings file (overrides config)
  --vehicle-id ID    serve vehicle ID (channels IMAGE/ID, POSE/ID, ...)
  --lcm-url URL      LCM URL (default $LCM_DEFAULT_URL or udpm default)
  --disabled         start with position estimation off (MISSION_CMD enables it)
  --log-level L      trace|debug|info|warn|error
  --print-config     print the effective configuration and exit
)";

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, settings_path, vehicle_id, lcm_url, log_level = "info";
  bool print_only = false, disabled = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) {
        std::cerr << "evp-slam: " << a << " needs a value\n" << kUsage;
        std::exit(2);
      }
      *out = argv[++i];
    };
    if (a == "--config") value(&config_path);
    else if (a == "--settings") value(&settings_path);
    else if (a == "--vehicle-id") value(&vehicle_id);
    else if (a == "--lcm-url") value(&lcm_url);
    else if (a == "--log-level") value(&log_level);
    else if (a == "--disabled") disabled = true;
    else if (a == "--print-config") print_only = true;
    else if (a == "-h" || a == "--help") {
      std::cout << kUsage;
      return 0;
    } else {
      std::cerr << "evp-slam: unknown option '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  try {
    evp::InitLogging("evp-slam", log_level);
    evp::slam_node::SlamNodeOptions options;
    if (!config_path.empty()) {
      options = evp::LoadOptionsFile<evp::slam_node::SlamNodeOptions>(config_path);
    }
    if (!settings_path.empty()) options.settings = settings_path;
    if (!vehicle_id.empty()) options.transport.vehicle_id = vehicle_id;
    if (!lcm_url.empty()) options.transport.lcm_url = lcm_url;
    if (disabled) options.start_enabled = false;
    options.Check();
    evp::slam::SlamOptions slam_options;
    if (!options.settings.empty()) evp::slam::LoadSettings(options.settings, &slam_options);
    slam_options.threading = options.threading;
    slam_options.Check();
    std::cout << "# evp-slam effective configuration\n"
              << evp::OptionsToYaml(options) << "\nslam:\n"
              << evp::OptionsToYaml(slam_options) << std::endl;
    if (print_only) return 0;
    const evp::StopToken stop = evp::InstallShutdownHandlers();
    evp::transport::Bus bus(options.transport);
    spdlog::info("LCM {}, listening on {}", bus.url(), bus.Channel(evp::channels::kImage));
    evp::slam_node::SlamNode node(options, slam_options, &bus);
    node.Run(stop);
    return 0;
  } catch (const evp::ConfigError& e) {
    std::cerr << "evp-slam: configuration error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "evp-slam: " << e.what() << "\n";
    return 1;
  }
}
