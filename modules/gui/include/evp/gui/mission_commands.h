#pragma once
/// The viewer's keyboard commands: which key sends which MISSION_CMD, and building the message.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "evp/mission_cmd_t.hpp"

namespace evp::gui {

/// One keyboard binding.
struct KeyBinding {
  char key;          ///< lower-case key
  int8_t type;       ///< mission_cmd_t::TYPE_*
  const char* help;  ///< what it does, a word or two for the on-screen legend
};

/// Every binding: s start, p stop/pause, r resume, e/d enable/disable estimation, l land,
/// x reset SLAM.
const std::vector<KeyBinding>& KeyBindings();

/// The command type bound to `key` (either case), or nullopt.
std::optional<int8_t> CommandForKey(int key);

/// Hands out increasing command ids and builds the messages. Not thread-safe: one per sender.
class CommandSequencer {
 public:
  /// `first_id` > 0 is the id of the first command.
  explicit CommandSequencer(int64_t first_id = 1) : next_id_(first_id > 0 ? first_id : 1) {}

  /// A mission_cmd_t of `type` issued at `utime` (microseconds), with the next id and sequence
  /// number; no configuration parts set.
  evp::mission_cmd_t Make(int8_t type, int64_t utime);

 private:
  int64_t next_id_;
  int64_t seq_ = 0;
};

}  // namespace evp::gui
