// evp-record: records LCM traffic into logs/ with lcm-logger; SIGINT stops it with every
// received message on disk.
#include <filesystem>
#include <iostream>

#include "evp/common/log.h"
#include "evp/record/log_reader.h"
#include "evp/record/recorder.h"

namespace {
constexpr const char* kUsage = R"(usage: evp-record [options]
  --config FILE      YAML options (unknown keys are errors); flags override it
  --dir DIR          log folder (default logs)
  --prefix NAME      file name prefix (default evp): DIR/NAME-YYYY-MM-DD-HHMMSS.lcm.NN
  --channels REGEX   channels to record (default .* = all)
  --split-mb MB      start a new file beyond MB megabytes (default 0 = one file)
  --lcm-url URL      LCM URL (default $LCM_DEFAULT_URL; recv_buf_size is added)
  --log-level L      trace|debug|info|warn|error
Stops on SIGINT/SIGTERM: lcm-logger gets SIGINT, flushes and exits; then the files and their
event counts are printed. Exit status: 0 clean stop; 1 lcm-logger failed or died; 2 bad options.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace evp;
  const StopToken stop = InstallShutdownHandlers();  // first: a SIGINT during start-up stops cleanly too
  record::RecordOptions options;
  std::string log_level = "info";
  try {
    std::string config;
    YAML::Node over(YAML::NodeType::Map);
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
        config = value();
      } else if (a == "--dir") {
        over["dir"] = value();
      } else if (a == "--prefix") {
        over["prefix"] = value();
      } else if (a == "--channels") {
        over["channels"] = value();
      } else if (a == "--split-mb") {
        over["split_mb"] = value();
      } else if (a == "--lcm-url") {
        over["transport"]["lcm_url"] = value();
      } else if (a == "--log-level") {
        log_level = value();
      } else {
        throw ConfigError("unknown option " + a + " (see --help)");
      }
    }
    InitLogging("evp-record", log_level);
    ReadConfigWithOverrides(config, over, &options);
  } catch (const ConfigError& e) {
    std::cerr << "evp-record: " << e.what() << "\n";
    return 2;
  }
  std::cout << "# evp-record effective config\n" << OptionsToYaml(options) << "\n" << std::flush;

  int status = 0;
  std::vector<std::string> files;
  try {
    record::Recorder recorder(options);
    const bool asked = recorder.WaitUntilStop(stop);
    status = recorder.Stop();
    files = recorder.Files();
    if (!asked) {
      std::cerr << "evp-record: " << options.logger << " exited by itself (status " << status << ")\n";
      if (status == 0) status = 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "evp-record: " << e.what() << "\n";
    return 1;
  }
  int64_t total = 0;
  for (const std::string& f : files) {
    int64_t n = 0;
    try {
      record::LogReader r(f);
      record::LogEvent e;
      while (r.Next(&e)) ++n;
    } catch (const std::exception&) {
    }
    total += n;
    std::cout << "evp-record: " << f << ": " << n << " events, "
              << std::filesystem::file_size(f) << " bytes\n";
  }
  std::cout << "evp-record: " << files.size() << " file(s), " << total << " events\n" << std::flush;
  if (status != 0) {
    std::cerr << "evp-record: " << options.logger << " exit status " << status << "\n";
    return 1;
  }
  return 0;
}
