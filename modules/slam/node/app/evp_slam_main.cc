// evp-slam: the base-station SLAM process. See evp/slam_node/slam_node.h.
#include <iostream>
#include <string>

#include "evp/common/command_line.h"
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
  --load-map FILE    start from a saved map and relocalise in it (load_map_path)
  --save-map-on-exit FILE  save the map when stopped (save_map_on_exit_path)
  --log-level L      trace|debug|info|warn|error
  --print-config     print the effective configuration and exit
)";

}  // namespace

int main(int argc, char** argv) {
  evp::CommandLine cli("evp-slam", kUsage);
  cli.Value("--settings", "settings");
  cli.Value("--vehicle-id", "transport.vehicle_id");
  cli.Value("--lcm-url", "transport.lcm_url");
  cli.Switch("--disabled", "start_enabled", false);
  cli.Value("--load-map", "load_map_path");
  cli.Value("--save-map-on-exit", "save_map_on_exit_path");
  try {
    if (cli.Parse(argc, argv) == evp::CommandLine::kHelp) return 0;
    evp::InitLogging("evp-slam", cli.log_level());
    evp::slam_node::SlamNodeOptions options;
    cli.Load(&options);
    evp::slam::SlamOptions slam_options;
    if (!options.settings.empty()) evp::slam::LoadSettings(options.settings, &slam_options);
    slam_options.threading = options.threading;
    slam_options.Check();
    std::cout << "# evp-slam effective configuration\n"
              << evp::OptionsToYaml(options) << "\nslam:\n"
              << evp::OptionsToYaml(slam_options) << std::endl;
    if (cli.print_config()) return 0;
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
