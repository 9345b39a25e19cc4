// evp-sheriff: a headless procman sheriff with a terminal status table
// (../shared/specs/procman.md).
#include <getopt.h>

#include <cstdio>
#include <string>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/procman/sheriff.h"

namespace {

void Usage(FILE* out) {
  std::fprintf(
      out,
      "usage: evp-sheriff [options] CONFIG [SCRIPT]\n"
      "  -l, --lone-ranger           also run a local deputy named \"localhost\"\n"
      "  -n, --no-gui                headless: print status changes (needs a script)\n"
      "  -o, --observer              never send orders, only watch\n"
      "      --on-script-complete exit|observe\n"
      "                              after the script: exit (default when headless) or observe\n"
      "      --script NAME           run script NAME (same as the SCRIPT argument)\n"
      "  -u, --lcmurl URL            LCM URL (default: $LCM_DEFAULT_URL or LCM's default)\n"
      "  -v, --verbose               debug logging\n"
      "  -h, --help                  this help\n"
      "In a terminal: a status table, and commands on stdin: start|stop|restart NAME\n"
      "(a command id, a group path or \"everything\"), script NAME, quit.\n");
}

}  // namespace

int main(int argc, char** argv) {
  evp::procman::SheriffOptions options;
  bool verbose = false;
  enum { kOnScriptComplete = 1000, kScript };
  static const option long_opts[] = {{"lone-ranger", no_argument, nullptr, 'l'},
                                     {"no-gui", no_argument, nullptr, 'n'},
                                     {"observer", no_argument, nullptr, 'o'},
                                     {"on-script-complete", required_argument, nullptr, kOnScriptComplete},
                                     {"script", required_argument, nullptr, kScript},
                                     {"lcmurl", required_argument, nullptr, 'u'},
                                     {"verbose", no_argument, nullptr, 'v'},
                                     {"help", no_argument, nullptr, 'h'},
                                     {nullptr, 0, nullptr, 0}};
  int c;
  while ((c = getopt_long(argc, argv, "lnou:vh", long_opts, nullptr)) != -1) {
    switch (c) {
      case 'l': options.lone_ranger = true; break;
      case 'n': options.no_gui = true; break;
      case 'o': options.observer = true; break;
      case 'u': options.lcm_url = optarg; break;
      case 'v': verbose = true; break;
      case kScript: options.script = optarg; break;
      case kOnScriptComplete: {
        const std::string v = optarg;
        if (v == "exit") {
          options.on_script_complete = evp::procman::OnScriptComplete::kExit;
        } else if (v == "observe") {
          options.on_script_complete = evp::procman::OnScriptComplete::kObserve;
        } else {
          std::fprintf(stderr, "evp-sheriff: --on-script-complete takes exit or observe\n");
          return 1;
        }
        break;
      }
      case 'h': Usage(stdout); return 0;
      default: Usage(stderr); return 1;
    }
  }
  if (optind >= argc) {
    Usage(stderr);
    return 1;
  }
  options.config_path = argv[optind++];
  if (optind < argc) {
    if (!options.script.empty()) {
      std::fprintf(stderr, "evp-sheriff: give the script either with --script or as SCRIPT\n");
      return 1;
    }
    options.script = argv[optind++];
  }
  if (optind < argc) {
    std::fprintf(stderr, "evp-sheriff: unexpected argument '%s'\n", argv[optind]);
    return 1;
  }
  if (options.observer && !options.script.empty()) {
    std::fprintf(stderr, "evp-sheriff: an observer (-o) sends no orders and cannot run a script\n");
    return 1;
  }
  if (options.no_gui && options.script.empty()) {
    std::fprintf(stderr, "evp-sheriff: -n/--no-gui needs a script\n");
    return 1;
  }
  evp::InitLogging("evp-sheriff", verbose ? "debug" : "info");
  const evp::StopToken stop = evp::InstallShutdownHandlers();
  try {
    return evp::procman::RunSheriff(options, stop, evp::ShutdownFd());
  } catch (const evp::ConfigError& e) {
    std::fprintf(stderr, "evp-sheriff: %s\n", e.what());
    return 1;
  }
}
