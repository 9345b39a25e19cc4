// evp-deputy: the procman deputy of this host (../shared/specs/procman.md).
#include <fcntl.h>
#include <getopt.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "evp/common/log.h"
#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/procman/deputy.h"

namespace {

void Usage(FILE* out) {
  std::fprintf(out,
               "usage: evp-deputy [options]\n"
               "  -i, --id NAME       deputy id (default: the host name)\n"
               "  -u, --lcmurl URL    LCM URL (default: $LCM_DEFAULT_URL or LCM's default)\n"
               "  -v, --verbose       debug logging\n"
               "  -l, --log PATH      write the log to PATH instead of stderr\n"
               "  -h, --help          this help\n"
               "Commands are run with execvp: their programs are looked up in this deputy's PATH.\n"
               "Exit codes: 0 after SIGINT/SIGTERM/SIGHUP/SIGQUIT, 1 on an OS or network error,\n"
               "2 if another deputy has the same id.\n");
}

void OnQuit(int) { kill(getpid(), SIGTERM); }

}  // namespace

int main(int argc, char** argv) {
  evp::procman::DeputyOptions options;
  bool verbose = false;
  std::string log_path;
  static const option long_opts[] = {{"id", required_argument, nullptr, 'i'},
                                     {"lcmurl", required_argument, nullptr, 'u'},
                                     {"verbose", no_argument, nullptr, 'v'},
                                     {"log", required_argument, nullptr, 'l'},
                                     {"help", no_argument, nullptr, 'h'},
                                     {nullptr, 0, nullptr, 0}};
  int c;
  while ((c = getopt_long(argc, argv, "i:u:vl:h", long_opts, nullptr)) != -1) {
    switch (c) {
      case 'i': options.id = optarg; break;
      case 'u': options.lcm_url = optarg; break;
      case 'v': verbose = true; break;
      case 'l': log_path = optarg; break;
      case 'h': Usage(stdout); return 0;
      default: Usage(stderr); return 1;
    }
  }
  if (optind < argc) {
    std::fprintf(stderr, "evp-deputy: unexpected argument '%s'\n", argv[optind]);
    Usage(stderr);
    return 1;
  }
  if (!log_path.empty()) {
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) {
      std::perror(("evp-deputy: cannot open log " + log_path).c_str());
      return 1;
    }
    dup2(fd, STDERR_FILENO);
    close(fd);
  }
  evp::InitLogging("evp-deputy", verbose ? "debug" : "info");
  const evp::StopToken stop = evp::InstallShutdownHandlers();
  struct sigaction sa {};
  sa.sa_handler = OnQuit;  // SIGQUIT stops like SIGTERM
  sigemptyset(&sa.sa_mask);
  sigaction(SIGQUIT, &sa, nullptr);
  // Orphans of our commands become our children, so we can kill and reap them.
  prctl(PR_SET_CHILD_SUBREAPER, 1);
  options.core.reap_strays = true;
  try {
    return evp::procman::RunDeputy(options, stop, evp::ShutdownFd());
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
