#pragma once
/// evp-record's core: runs the real lcm-logger as a child process into a log folder, with
/// dated file names and size rotation, and stops it cleanly.
///
/// lcm-logger 1.3.1 quirks handled here: the URL goes as --lcm-url=URL (-l URL is rejected),
/// -i and -s are used in their short forms (the long --increment/--strftime swallow the next
/// argument), and --split-mb needs -i. Files are named <dir>/<prefix>-YYYY-MM-DD-HHMMSS.lcm.NN
/// (NN = 00, 01, ... as rotation starts new files).

#include <sys/types.h>

#include <string>
#include <vector>

#include "evp/common/options.h"
#include "evp/common/stop_token.h"
#include "evp/transport/bus.h"

namespace evp::record {

struct RecordOptions {
  std::string dir = "logs";         ///< folder of the logs (created)
  std::string prefix = "evp";       ///< file name prefix
  std::string channels = ".*";      ///< channel regex (LCM: anchored at both ends)
  double split_mb = 0;              ///< start a new file beyond this size, MB; 0 = never
  std::string logger = "lcm-logger";  ///< the lcm-logger program
  double stop_timeout_s = 5.0;      ///< time lcm-logger gets to flush after SIGINT, seconds
  transport::TransportOptions transport;  ///< lcm_url, recv_buf_bytes

  template <class V>
  void Fields(V& v) {
    v("dir", dir, "");
    v("prefix", prefix, "");
    v("channels", channels, "regex");
    v("split_mb", split_mb, "MB, 0 = one file");
    v("logger", logger, "program");
    v("stop_timeout_s", stop_timeout_s, "s");
    v("transport", transport, "");
  }
  void Check() const;
};

/// The lcm-logger command line for `options` (argv[0] first).
std::vector<std::string> LoggerCommand(const RecordOptions& options);

/// A running lcm-logger. Not thread-safe.
class Recorder {
 public:
  /// Creates the folder and starts lcm-logger; throws RecordError (log_reader.h) if it cannot.
  explicit Recorder(const RecordOptions& options);
  /// Stops the logger if it still runs.
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Waits until `stop` is requested (SIGINT/SIGTERM) or the logger exits by itself.
  /// True if stop was requested, false if the logger died first.
  bool WaitUntilStop(const StopToken& stop);

  /// Sends SIGINT to the logger and waits (up to stop_timeout_s, then SIGKILL) for it to flush
  /// and exit. Returns its exit status (0 = clean), 128+signal if killed. Idempotent.
  int Stop();

  /// The log files this recording wrote (matching the name pattern, created since start),
  /// sorted.
  std::vector<std::string> Files() const;
  pid_t pid() const { return pid_; }

 private:
  bool Reap(int timeout_ms);

  RecordOptions options_;
  pid_t pid_ = -1;
  int pidfd_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string first_name_prefix_;  // <dir>/<prefix>-
  int64_t start_wall_us_ = 0;
};

}  // namespace evp::record
