// evp-flight: the simulated drone (model, sensors, controller, missions) on the bus.
#include <iostream>
#include <memory>
#include <string>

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
  std::string log_level = "info";
  bool print_only = false;
  try {
    std::string config_file;
    std::optional<std::string> mission, lcm_url, vehicle;
    std::optional<int64_t> seed;
    std::optional<double> speed, duration;
    bool start = false, estimation = false;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw ConfigError(a + " needs a value");
        return argv[++i];
      };
      auto number = [&](const std::string& v) {
        try {
          std::size_t used = 0;
          const double d = std::stod(v, &used);
          if (used != v.size()) throw std::invalid_argument(v);
          return d;
        } catch (const std::exception&) {
          throw ConfigError(a + ": not a number: '" + v + "'");
        }
      };
      if (a == "-h" || a == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--config") {
        config_file = value();
      } else if (a == "--mission") {
        mission = value();
      } else if (a == "--start") {
        start = true;
      } else if (a == "--enable-estimation") {
        estimation = true;
      } else if (a == "--seed") {
        seed = static_cast<int64_t>(number(value()));
      } else if (a == "--speed") {
        speed = number(value());
      } else if (a == "--duration") {
        duration = number(value());
      } else if (a == "--lcm-url") {
        lcm_url = value();
      } else if (a == "--vehicle-id") {
        vehicle = value();
      } else if (a == "--log-level") {
        log_level = value();
      } else if (a == "--print-config") {
        print_only = true;
      } else {
        throw ConfigError("unknown option " + a + " (see --help)");
      }
    }
    InitLogging("evp-flight", log_level);
    if (!config_file.empty()) {
      detail::Reader r(LoadYamlFile(config_file), "");
      options.Fields(r);
      r.Finish();
    }
    if (mission) options.mission_file = *mission;
    if (start) options.start = true;
    if (estimation) options.enable_estimation = true;
    if (seed) options.flight.seed = *seed;
    if (speed) options.speed = *speed;
    if (duration) options.duration_s = *duration;
    if (lcm_url) options.transport.lcm_url = *lcm_url;
    if (vehicle) options.transport.vehicle_id = *vehicle;
    options.Check();
    if (!options.mission_file.empty()) LoadOptionsFile<flight::MissionSpec>(options.mission_file);
  } catch (const ConfigError& e) {
    std::cerr << "evp-flight: " << e.what() << "\n";
    return 2;
  }
  std::cout << "# evp-flight effective config\n" << OptionsToYaml(options) << "\n" << std::flush;
  if (print_only) return 0;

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
