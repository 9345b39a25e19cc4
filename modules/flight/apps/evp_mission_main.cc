// evp-mission: sends one MISSION_CMD and waits for its acknowledgement.
#include <atomic>
#include <iostream>
#include <mutex>
#include <string>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/common/time.h"
#include "evp/flight/mission_client.h"
#include "evp/telemetry_t.hpp"
#include "evp/transport/bus.h"

namespace {

constexpr const char* kUsage = R"(usage: evp-mission [options] COMMAND [MISSION.yaml]
COMMAND: configure MISSION.yaml | start | stop | resume | enable-estimation |
         disable-estimation | reset-slam | return | land | save-map PATH |
         load-map PATH | wait STATE
  save-map PATH        evp-slam saves its map to PATH (on the SLAM's host)
  load-map PATH        evp-slam replaces its map by the saved one at PATH and relocalises in it
  wait STATE           sends nothing: waits until TELEMETRY reports the mission state STATE
                       (idle|configured|taking-off|flying|paused|returning|landing|landed|
                       failsafe); exit 0 when reached, 2 on timeout (--timeout)
  --source SRC         wait: also require the position source SRC (gps|vision|none)
  --images N           wait: also require N IMAGE messages seen by the drone (TELEMETRY
                       images_sent: the camera streams)
  --pose-timeout S     configure: also send link settings (pose timeout, seconds)
  --telemetry-rate HZ  configure: link telemetry rate (with --pose-timeout; 0 = unchanged)
  --max-image-rate HZ  configure: link image rate (with --pose-timeout; 0 = camera fps)
  --from NODE          whose acknowledgement to wait for (default evp-flight; reset-slam,
                       save-map, load-map: evp-slam; "any" = the first node that answers)
  --timeout S          give up after S seconds (default 5)
  --retry S            retransmit every S seconds with the same command_id (default 0.5)
  --lcm-url URL        LCM URL (default $LCM_DEFAULT_URL)
  --vehicle-id ID      vehicle suffix of the channels
Prints "accepted" or "refused: <reason>". Exit status: 0 accepted, 1 refused, 2 no
acknowledgement in time, 3 bad arguments or mission file, 4 the bus cannot be opened.
)";

// `evp-mission wait STATE`: follows TELEMETRY until the drone reports STATE. With `source`
// non-empty, the position source must also be `source` (gps|vision|none); with `min_images` > 0,
// the drone must also have seen that many IMAGE messages on the bus (the camera streams).
int WaitForState(const std::string& state, const std::string& source, int64_t min_images,
                 const evp::transport::TransportOptions& transport, double timeout_s) {
  using namespace evp;
  static const char* kNames[] = {"idle",      "configured", "taking-off", "flying",  "paused",
                                 "returning", "landing",    "landed",     "failsafe"};
  int wanted = -1;
  for (int i = 0; i < 9; ++i) {
    if (state == kNames[i]) wanted = i;
  }
  if (wanted < 0) {
    std::cerr << "evp-mission: unknown state '" << state << "' (see --help)\n";
    return 3;
  }
  static const char* kSources[] = {"gps", "vision", "none"};  // telemetry_t.SOURCE_*
  int wanted_source = -1;
  for (int i = 0; i < 3; ++i) {
    if (source == kSources[i]) wanted_source = i;
  }
  if (!source.empty() && wanted_source < 0) {
    std::cerr << "evp-mission: unknown position source '" << source << "' (gps|vision|none)\n";
    return 3;
  }
  const StopToken stop = InstallShutdownHandlers();
  try {
    transport::Bus bus(transport);
    struct Seen {
      int state = -1, source = -1;
      int64_t images = 0;
    };
    std::mutex mutex;
    Seen latest;
    bus.Subscribe<evp::telemetry_t>(channels::kTelemetry,
                                    [&](const evp::telemetry_t& t, const transport::RxInfo&) {
                                      std::lock_guard<std::mutex> lock(mutex);
                                      latest = {t.mission_state, t.position_source, t.images_sent};
                                    });
    const int64_t deadline = MonotonicUs() + SecondsToUs(timeout_s);
    Seen last;
    bool images_reported = false;
    while (!stop.StopRequested() && MonotonicUs() < deadline) {
      bus.HandleFor(100);
      Seen now;
      {
        std::lock_guard<std::mutex> lock(mutex);
        now = latest;
      }
      if (now.state < 0 || now.state >= 9 || now.source < 0 || now.source >= 3) continue;
      if (now.state != last.state || now.source != last.source) {
        std::cout << "mission state: " << kNames[now.state]
                  << ", position source: " << kSources[now.source] << "\n" << std::flush;
      }
      const bool images_ok = now.images >= min_images;
      if (min_images > 0 && images_ok && !images_reported) {
        std::cout << "images seen by the drone: " << now.images << "\n" << std::flush;
        images_reported = true;
      }
      last = now;
      if (now.state == wanted && (wanted_source < 0 || now.source == wanted_source) && images_ok) {
        return 0;
      }
    }
    std::cout << "wait " << state << (source.empty() ? "" : " on " + source)
              << (min_images > 0 ? " with " + std::to_string(min_images) + " images" : "")
              << ": not reached within " << timeout_s << " s (images seen: " << last.images
              << ")\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "evp-mission: " << e.what() << "\n";
    return 4;
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace evp;
  transport::TransportOptions transport;
  std::string command, mission_file, from, source;
  int64_t min_images = 0;
  double timeout_s = 5.0, retry_s = 0.5;
  std::optional<flight::LinkSpec> link;
  flight::MissionSpec mission;
  int type = 0;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw ConfigError(a + " needs a value");
        return argv[++i];
      };
      auto number = [&]() {
        const std::string v = value();
        try {
          return std::stod(v);
        } catch (const std::exception&) {
          throw ConfigError(a + ": not a number: '" + v + "'");
        }
      };
      if (a == "-h" || a == "--help") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--pose-timeout") {
        if (!link) link = flight::LinkSpec{};
        link->pose_timeout_s = number();
      } else if (a == "--telemetry-rate") {
        if (!link) link = flight::LinkSpec{};
        link->telemetry_rate_hz = number();
      } else if (a == "--max-image-rate") {
        if (!link) link = flight::LinkSpec{};
        link->max_image_rate_hz = number();
      } else if (a == "--from") {
        from = value();
      } else if (a == "--source") {
        source = value();
      } else if (a == "--images") {
        min_images = static_cast<int64_t>(number());
        EVP_CONFIG_CHECK(min_images >= 0, "--images must be >= 0");
      } else if (a == "--timeout") {
        timeout_s = number();
      } else if (a == "--retry") {
        retry_s = number();
      } else if (a == "--lcm-url") {
        transport.lcm_url = value();
      } else if (a == "--vehicle-id") {
        transport.vehicle_id = value();
      } else if (!a.empty() && a[0] == '-') {
        throw ConfigError("unknown option " + a + " (see --help)");
      } else if (command.empty()) {
        command = a;
      } else if (mission_file.empty()) {
        mission_file = a;
      } else {
        throw ConfigError("unexpected argument " + a);
      }
    }
    if (command.empty()) throw ConfigError("no command (see --help)");
    if (command == "wait") {
      return WaitForState(mission_file, source, min_images, transport, timeout_s);
    }
    if (!source.empty() || min_images > 0) throw ConfigError("--source and --images only with wait");
    const std::optional<int> t = flight::CommandTypeFromName(command);
    if (!t) throw ConfigError("unknown command '" + command + "' (see --help)");
    type = *t;
    if (type == evp::mission_cmd_t::TYPE_CONFIGURE) {
      if (mission_file.empty()) throw ConfigError("configure needs a mission file");
      // Read strictly (unknown keys are errors) but let the drone judge the values, so that a
      // refusal with its reason comes back from the receiver.
      detail::Reader r(LoadYamlFile(mission_file), "");
      mission.Fields(r);
      r.Finish();
    } else if (type == evp::mission_cmd_t::TYPE_SAVE_MAP ||
               type == evp::mission_cmd_t::TYPE_LOAD_MAP) {
      if (mission_file.empty()) throw ConfigError(command + " needs the map file's path");
      if (link) throw ConfigError("link settings only with configure");
    } else if (!mission_file.empty()) {
      throw ConfigError(command + " takes no file");
    } else if (link) {
      throw ConfigError("link settings only with configure");
    }
    const bool slam_command = type == evp::mission_cmd_t::TYPE_RESET_SLAM ||
                              type == evp::mission_cmd_t::TYPE_SAVE_MAP ||
                              type == evp::mission_cmd_t::TYPE_LOAD_MAP;
    if (from.empty()) from = slam_command ? "evp-slam" : "evp-flight";
    EVP_CONFIG_CHECK(timeout_s > 0 && retry_s > 0, "--timeout and --retry must be > 0");
    InitLogging("evp-mission", "warn");
  } catch (const ConfigError& e) {
    std::cerr << "evp-mission: " << e.what() << "\n";
    return 3;
  }
  const StopToken stop = InstallShutdownHandlers();
  std::unique_ptr<transport::Bus> bus;
  try {
    bus = std::make_unique<transport::Bus>(transport);
  } catch (const std::exception& e) {
    std::cerr << "evp-mission: " << e.what() << "\n";
    return 4;
  }
  flight::MissionClient client(bus.get());
  const int64_t id = WallTimeUs();  // unique per sender, > 0
  const bool configure = type == evp::mission_cmd_t::TYPE_CONFIGURE;
  evp::mission_cmd_t cmd = flight::MakeCommand(id, type, configure ? &mission : nullptr,
                                               configure && link ? &*link : nullptr, id);
  if (type == evp::mission_cmd_t::TYPE_SAVE_MAP || type == evp::mission_cmd_t::TYPE_LOAD_MAP) {
    cmd.map_path = mission_file;
  }
  const flight::AckResult r = client.SendAndWait(cmd, from, timeout_s, retry_s, stop);
  switch (r.status) {
    case flight::AckResult::kAccepted:
      std::cout << command << " (command " << id << "): accepted by " << r.node << "\n";
      return 0;
    case flight::AckResult::kRefused:
      std::cout << command << " (command " << id << "): refused by " << r.node << ": " << r.reason
                << "\n";
      return 1;
    case flight::AckResult::kTimeout:
      break;
  }
  std::cout << command << " (command " << id << "): no acknowledgement from " << from << " within "
            << timeout_s << " s (" << r.sends << " sends)\n";
  return 2;
}
