// evp-record: records LCM traffic into logs/ with lcm-logger; SIGINT stops it with every
// received message on disk.
#include <filesystem>
#include <iostream>

#include "evp/common/command_line.h"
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
  --print-config     print the effective config and exit
Stops on SIGINT/SIGTERM: lcm-logger gets SIGINT, flushes and exits; then the files and their
event counts are printed. Exit status: 0 clean stop; 1 lcm-logger failed or died; 2 bad options.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace evp;
  const StopToken stop = InstallShutdownHandlers();  // first: a SIGINT during start-up stops cleanly too
  record::RecordOptions options;
  CommandLine cli("evp-record", kUsage);
  cli.Value("--dir", "dir");
  cli.Value("--prefix", "prefix");
  cli.Value("--channels", "channels");
  cli.Value("--split-mb", "split_mb");
  cli.Value("--lcm-url", "transport.lcm_url");
  if (const std::optional<int> code = cli.Setup(argc, argv, &options)) return *code;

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
