// evp-flight: the simulated drone (model, sensors, controller, missions) on the bus.
#include <iostream>
#include <memory>
#include <string>

#include "evp/common/command_line.h"
#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/common/time.h"
#include "evp/flight/flight_node.h"

namespace {

constexpr const char* kUsage = R"(usage: evp-flight [options]
  --config FILE        YAML options (FlightNodeOptions; unknown keys are errors)
  --mission FILE       YAML mission configured at start-up (see config/flight/*.yaml)
  --start              start that mission at start-up (after startup_delay_s)
  --enable-estimation  fly on POSE once it arrives (GPS-denied flight)
  --seed N             seed of every random process (default 1)
  --speed X            simulated seconds per second (default 1; 0 = as fast as possible)
  --duration S         stop after S simulated seconds (default: run until SIGINT)
  --lcm-url URL        LCM URL (default $LCM_DEFAULT_URL)
  --vehicle-id ID      vehicle suffix of the channels
  --log-level L        trace|debug|info|warn|error
  --print-config       print the effective config and exit
Publishes TELEMETRY and GROUND_TRUTH, subscribes MISSION_CMD and POSE, reports STATUS.
Exit status: 0 stopped; 2 bad options; 4 the bus cannot be opened.
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace evp;
  flight::FlightNodeOptions options;
  CommandLine cli("evp-flight", kUsage);
  cli.Value("--mission", "mission_file");
  cli.Switch("--start", "start");
  cli.Switch("--enable-estimation", "enable_estimation");
  cli.Value("--seed", "flight.seed");
  cli.Value("--speed", "speed");
  cli.Value("--duration", "duration_s");
  cli.Value("--lcm-url", "transport.lcm_url");
  cli.Value("--vehicle-id", "transport.vehicle_id");
  try {
    if (cli.Parse(argc, argv) == CommandLine::kHelp) return 0;
    InitLogging("evp-flight", cli.log_level());
    cli.Load(&options);
    if (!options.mission_file.empty()) LoadOptionsFile<flight::MissionSpec>(options.mission_file);
  } catch (const ConfigError& e) {
    std::cerr << "evp-flight: " << e.what() << "\n";
    return 2;
  }
  PrintEffectiveConfig("evp-flight", options);
  if (cli.print_config()) return 0;

  const StopToken stop = InstallShutdownHandlers();
  std::unique_ptr<transport::Bus> bus;
  try {
    bus = std::make_unique<transport::Bus>(options.transport);
  } catch (const std::exception& e) {
    std::cerr << "evp-flight: " << e.what() << "\n";
    return 4;
  }
  flight::FlightNode node(options, bus.get(), WallTimeUs());
  spdlog::info("simulating at {}x real time on {}", options.speed, bus->url());
  node.Run(stop);
  const flight::FlightSim& sim = node.sim();
  std::cout << "evp-flight: " << sim.elapsed_s() << " s simulated, state "
            << flight::ToString(sim.state()) << ", " << node.telemetry_published()
            << " telemetry, " << node.ground_truth_published() << " ground truth messages\n"
            << std::flush;
  return 0;
}
