#pragma once
/// Exports an LCM log to an SQLite database a user can query with sqlite3.
///
/// One table per message type, named after it without "_t" (image, pose, telemetry,
/// mission_cmd, body_state, slam_map, slam_status, node_status), created when the log holds
/// such messages. Every table starts with: event (log event number), channel, log_utime
/// (receive time in the log, us), then the decoded fields: header as seq, utime, frame_id;
/// fixed arrays as name_0, name_1, ...; nested structs as prefix_field; variable arrays
/// (waypoints, acks, counters, keyframes, map points) as JSON text. Each table has an index on
/// utime. image rows carry metadata, and the JPEG/RAW bytes in `data` only with with_images
/// (NULL otherwise). Types are recognised by their LCM fingerprint, so any channel name
/// (vehicle suffixes included) works; events of other types are counted per channel as
/// unknown. Two more tables: `channels` (channel, type, messages, unknown, undecodable) and
/// `log_info` (key, value: source file, events, damage).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "evp/record/log_reader.h"

namespace evp::record {

struct Log2DbOptions {
  bool with_images = false;  ///< store image data blobs
  bool resync = true;        ///< after damage, look for the next good event
};

/// What an export did.
struct Log2DbReport {
  int64_t events = 0;                          ///< intact events read
  std::map<std::string, int64_t> rows;         ///< table -> rows written
  std::map<std::string, int64_t> unknown;      ///< channel -> events of unknown type
  std::map<std::string, int64_t> undecodable;  ///< channel -> events of a known type that failed to decode
  std::vector<LogDamage> damage;               ///< empty for an intact log
  /// A human-readable summary (several lines).
  std::string Summary() const;
};

/// Reads `log_path`, (re)creates `db_path`, writes every intact event. Damage in the log does
/// not throw: what could be read is exported and the damage is in the report. Throws
/// RecordError if the log cannot be opened or the database cannot be written.
Log2DbReport ExportLogToDb(const std::string& log_path, const std::string& db_path,
                           const Log2DbOptions& options = {});

}  // namespace evp::record
