// evp-mavlink: bridge between the EVP bus and a PX4/ArduPilot autopilot (MAVLink 2 over UDP).
#include <iostream>
#include <memory>
#include <string>

#include "evp/common/command_line.h"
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
  CommandLine cli("evp-mavlink", kUsage);
  cli.Value("--local-port", "local_port");
  cli.Custom("--remote", [](const std::string& v, YAML::Node* o) {
    const auto colon = v.rfind(':');
    if (colon == std::string::npos) throw ConfigError("--remote needs HOST:PORT");
    (*o)["remote_host"] = v.substr(0, colon);
    (*o)["remote_port"] = v.substr(colon + 1);
  });
  cli.Custom("--serial", [](const std::string& v, YAML::Node* o) {
    const auto colon = v.rfind(':');
    (*o)["serial_device"] = v.substr(0, colon);
    if (colon != std::string::npos) (*o)["serial_baud"] = v.substr(colon + 1);
  });
  cli.Value("--output", "output");
  cli.Value("--sysid", "sysid");
  cli.Value("--compid", "compid");
  cli.Value("--lcm-url", "transport.lcm_url");
  cli.Value("--vehicle-id", "transport.vehicle_id");
  if (const std::optional<int> code = cli.Setup(argc, argv, &options)) return *code;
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
