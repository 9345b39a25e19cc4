// evp-mavlink: bridge between the EVP bus and a PX4/ArduPilot autopilot (MAVLink 2 over UDP).
#include <iostream>
#include <memory>
#include <string>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/flight/mavlink_bridge.h"

namespace {
constexpr const char* kUsage = R"(usage: evp-mavlink [options]
  --config FILE        YAML options (MavlinkBridgeOptions; unknown keys are errors)
  --local-port N       UDP port to listen on for the autopilot (default 14540)
  --remote HOST:PORT   where the autopilot listens (default 127.0.0.1:14580; port 0 = reply
                       to the last sender)
  --serial DEV[:BAUD]  use a serial line instead of UDP (default baud 57600)
  --output O           vision_position_estimate | odometry | both
  --sysid N --compid N our MAVLink ids (default 1, 197)
  --lcm-url URL        LCM URL (default $LCM_DEFAULT_URL)
  --vehicle-id ID      vehicle suffix of the channels
  --log-level L        trace|debug|info|warn|error
  --print-config       print the effective config and exit
POSE -> VISION_POSITION_ESTIMATE / ODOMETRY (NED/FRD); autopilot HEARTBEAT, ATTITUDE,
LOCAL_POSITION_NED, DISTANCE_SENSOR, GPS_RAW_INT, SYS_STATUS -> TELEMETRY.
Exit status: 0 stopped; 2 bad options; 4 the bus, the socket or the serial line cannot be opened.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace evp;
  flight::MavlinkBridgeOptions options;
  std::string log_level = "info";
  bool print_only = false;
  try {
    std::string config_file;
    YAML::Node overrides(YAML::NodeType::Map);
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw ConfigError(a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--config") {
        config_file = value();
      } else if (a == "--local-port") {
        overrides["local_port"] = value();
      } else if (a == "--remote") {
        const std::string v = value();
        const auto colon = v.rfind(':');
        if (colon == std::string::npos) throw ConfigError("--remote needs HOST:PORT");
        overrides["remote_host"] = v.substr(0, colon);
        overrides["remote_port"] = v.substr(colon + 1);
      } else if (a == "--serial") {
        const std::string v = value();
        const auto colon = v.rfind(':');
        overrides["serial_device"] = v.substr(0, colon);
        if (colon != std::string::npos) overrides["serial_baud"] = v.substr(colon + 1);
      } else if (a == "--output") {
        overrides["output"] = value();
      } else if (a == "--sysid") {
        overrides["sysid"] = value();
      } else if (a == "--compid") {
        overrides["compid"] = value();
      } else if (a == "--lcm-url") {
        overrides["transport"]["lcm_url"] = value();
      } else if (a == "--vehicle-id") {
        overrides["transport"]["vehicle_id"] = value();
      } else if (a == "--log-level") {
        log_level = value();
      } else if (a == "--print-config") {
        print_only = true;
      } else {
        throw ConfigError("unknown option " + a + " (see --help)");
      }
    }
    InitLogging("evp-mavlink", log_level);
    ReadConfigWithOverrides(config_file, overrides, &options);
  } catch (const ConfigError& e) {
    std::cerr << "evp-mavlink: " << e.what() << "\n";
    return 2;
  }
  std::cout << "# evp-mavlink effective config\n" << OptionsToYaml(options) << "\n" << std::flush;
  if (print_only) return 0;
  const StopToken stop = InstallShutdownHandlers();
  std::unique_ptr<transport::Bus> bus;
  std::unique_ptr<flight::MavlinkBridge> bridge;
  try {
    bus = std::make_unique<transport::Bus>(options.transport);
    bridge = std::make_unique<flight::MavlinkBridge>(options, bus.get());
  } catch (const std::exception& e) {
    std::cerr << "evp-mavlink: " << e.what() << "\n";
    return 4;
  }
  if (options.serial_device.empty()) {
    spdlog::info("bridging {} <-> UDP :{}", bus->url(), bridge->local_port());
  } else {
    spdlog::info("bridging {} <-> {} at {} baud", bus->url(), options.serial_device, options.serial_baud);
  }
  bridge->Run(stop);
  std::cout << "evp-mavlink: " << bridge->counters().Get("poses.forwarded") << " poses forwarded, "
            << bridge->counters().Get("mavlink.rx.ok") << " autopilot messages\n";
  return 0;
}
