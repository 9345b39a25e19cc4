#include "evp/gui/mission_commands.h"

#include <gtest/gtest.h>

#include <set>

namespace evp::gui {
namespace {

TEST(MissionCommands, KeysMapToCommandTypes) {
  EXPECT_EQ(CommandForKey('s'), evp::mission_cmd_t::TYPE_START);
  EXPECT_EQ(CommandForKey('S'), evp::mission_cmd_t::TYPE_START);
  EXPECT_EQ(CommandForKey('p'), evp::mission_cmd_t::TYPE_STOP);
  EXPECT_EQ(CommandForKey('r'), evp::mission_cmd_t::TYPE_RESUME);
  EXPECT_EQ(CommandForKey('e'), evp::mission_cmd_t::TYPE_ENABLE_ESTIMATION);
  EXPECT_EQ(CommandForKey('d'), evp::mission_cmd_t::TYPE_DISABLE_ESTIMATION);
  EXPECT_EQ(CommandForKey('l'), evp::mission_cmd_t::TYPE_LAND);
  EXPECT_EQ(CommandForKey('x'), evp::mission_cmd_t::TYPE_RESET_SLAM);
  EXPECT_FALSE(CommandForKey('q'));
  EXPECT_FALSE(CommandForKey('f'));
  EXPECT_FALSE(CommandForKey(-5));
  EXPECT_FALSE(CommandForKey(1000));
  std::set<char> keys;
  for (const auto& b : KeyBindings()) EXPECT_TRUE(keys.insert(b.key).second) << b.key;
}

TEST(MissionCommands, IdsIncreaseAndMessagesAreValid) {
  CommandSequencer seq(41);
  auto a = seq.Make(evp::mission_cmd_t::TYPE_START, 1000);
  auto b = seq.Make(evp::mission_cmd_t::TYPE_LAND, 2000);
  EXPECT_EQ(a.command_id, 41);
  EXPECT_EQ(b.command_id, 42);
  EXPECT_EQ(a.header.seq + 1, b.header.seq);
  EXPECT_EQ(b.header.utime, 2000);
  EXPECT_EQ(b.type, evp::mission_cmd_t::TYPE_LAND);
  EXPECT_FALSE(b.has_camera || b.has_slam || b.has_mission || b.has_link);
  EXPECT_EQ(b.mission.num_waypoints, 0);
  EXPECT_EQ(CommandSequencer(0).Make(evp::mission_cmd_t::TYPE_STOP, 0).command_id, 1);
}

}  // namespace
}  // namespace evp::gui
