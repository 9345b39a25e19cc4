#pragma once
/// Reads LCM log files directly (the format lcm-logger writes), reporting damage precisely.
///
/// Format: per event a 28-byte big-endian header (sync word 0xEDA1DA01, int64 event number,
/// int64 timestamp in microseconds, uint32 channel length, uint32 data length), then the
/// channel name (no NUL) and the data.
///
///   LogReader log(path);                       // throws RecordError if it cannot open
///   LogEvent e;
///   while (log.Next(&e)) Use(e);
///   for (const LogDamage& d : log.damage()) Report(d.offset, d.reason);

#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace evp::record {

/// A file could not be opened, read or written.
class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One event of a log.
struct LogEvent {
  int64_t offset = 0;        ///< byte offset of the event header in the file
  int64_t event_number = 0;  ///< as written by the logger
  int64_t utime = 0;         ///< receive time, microseconds since the epoch
  std::string channel;
  std::vector<uint8_t> data;
};

/// A damaged region: where it starts and what was wrong.
struct LogDamage {
  int64_t offset = 0;         ///< byte offset where the damage was found
  int64_t skipped_bytes = 0;  ///< bytes skipped before the next good event (to the end if none)
  std::string reason;         ///< "bad sync word 0x...", "truncated event ...", ...
};

/// Sequential reader. Not thread-safe.
class LogReader {
 public:
  static constexpr uint32_t kSyncWord = 0xEDA1DA01u;
  static constexpr uint32_t kMaxChannelLength = 256;
  static constexpr int kHeaderBytes = 28;

  /// `resync`: after damage, scan forward for the next plausible event header and go on;
  /// otherwise stop at the first damage.
  explicit LogReader(const std::string& path, bool resync = true);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  /// The next intact event; false at the end of the file or (without resync) at damage.
  bool Next(LogEvent* event);

  const std::vector<LogDamage>& damage() const { return damage_; }
  int64_t file_size() const { return file_size_; }
  /// Events returned so far.
  int64_t events() const { return events_; }

 private:
  enum class HeaderCheck { kOk, kTruncated, kBad };
  HeaderCheck ReadEventAt(int64_t offset, LogEvent* event, std::string* why);
  bool Resync(int64_t from);

  std::string path_;
  std::FILE* file_ = nullptr;
  bool resync_;
  int64_t file_size_ = 0;
  int64_t pos_ = 0;
  int64_t events_ = 0;
  bool done_ = false;
  std::vector<LogDamage> damage_;
};

}  // namespace evp::record
