#include "evp/gui/mission_commands.h"

#include <cctype>

namespace evp::gui {

const std::vector<KeyBinding>& KeyBindings() {
  static const std::vector<KeyBinding> bindings = {
      {'s', evp::mission_cmd_t::TYPE_START, "start"},
      {'p', evp::mission_cmd_t::TYPE_STOP, "pause"},
      {'r', evp::mission_cmd_t::TYPE_RESUME, "resume"},
      {'e', evp::mission_cmd_t::TYPE_ENABLE_ESTIMATION, "estimation on"},
      {'d', evp::mission_cmd_t::TYPE_DISABLE_ESTIMATION, "estimation off"},
      {'l', evp::mission_cmd_t::TYPE_LAND, "land"},
      {'x', evp::mission_cmd_t::TYPE_RESET_SLAM, "reset SLAM"},
  };
  return bindings;
}

std::optional<int8_t> CommandForKey(int key) {
  if (key < 0 || key > 255) return std::nullopt;
  const int lower = std::tolower(key);
  for (const auto& b : KeyBindings()) {
    if (b.key == lower) return b.type;
  }
  return std::nullopt;
}

evp::mission_cmd_t CommandSequencer::Make(int8_t type, int64_t utime) {
  evp::mission_cmd_t cmd{};
  cmd.header.seq = seq_++;
  cmd.header.utime = utime;
  cmd.header.frame_id = "";
  cmd.command_id = next_id_++;
  cmd.type = type;
  cmd.has_camera = false;
  cmd.has_slam = false;
  cmd.has_mission = false;
  cmd.has_link = false;
  cmd.mission.num_waypoints = 0;
  return cmd;
}

}  // namespace evp::gui
