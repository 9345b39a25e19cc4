#pragma once
/// The procman config file (.pmd): commands in nested groups, and scripts.
/// Grammar and attribute rules: ../shared/specs/procman.md ("Config file grammar").

#include <string>
#include <vector>

#include "evp/common/options.h"

namespace evp::procman {

/// A malformed config file: the message names the origin, line and column (1-based).
class ConfigParseError : public ConfigError {
 public:
  ConfigParseError(const std::string& origin, int line, int column, const std::string& what);
  int line() const { return line_; }
  int column() const { return column_; }

 private:
  int line_;
  int column_;
};

/// Default stop signal (SIGINT) and grace period before SIGKILL.
inline constexpr int kDefaultStopSignal = 2;
inline constexpr int kDefaultStopTimeAllowedS = 7;

/// One `cmd` block, with its attributes resolved.
struct CommandSpec {
  std::string id;            ///< command id (unique per deputy, no '/')
  std::string exec;          ///< command line, split by the deputy (exec_split.h)
  std::string deputy;        ///< deputy id; "" = not given (the sheriff uses its host name)
  std::string group;         ///< group path "outer/inner", "" at top level
  bool auto_respawn = false;
  int stop_signal = kDefaultStopSignal;
  int stop_time_allowed_s = kDefaultStopTimeAllowedS;  ///< seconds before SIGKILL
  int line = 0;              ///< where the block starts in the file
  int column = 0;
};

/// The status a script waits for.
enum class WaitStatus {
  kNone,     ///< no wait
  kRunning,  ///< met by Running or Stopped
  kStopped,  ///< met by Stopped
};

/// One script action.
struct ScriptAction {
  enum class Kind { kStart, kStop, kRestart, kWaitMs, kWaitStatus, kRunScript };
  enum class Target { kEverything, kCmd, kGroup };
  Kind kind = Kind::kStart;
  Target target = Target::kEverything;
  std::string name;          ///< command id, group path or script name
  WaitStatus wait = WaitStatus::kNone;
  int wait_ms = 0;           ///< for kWaitMs
  int line = 0;
  int column = 0;
};

/// One `script` block.
struct Script {
  std::string name;
  std::vector<ScriptAction> actions;
  int line = 0;
  int column = 0;
};

/// A parsed config file, commands and scripts in file order.
struct Config {
  std::vector<CommandSpec> commands;
  std::vector<Script> scripts;
  /// The script called `name`, or nullptr.
  const Script* FindScript(const std::string& name) const;
};

/// Parses config text. `origin` (a file name) prefixes error messages.
/// Throws ConfigParseError on any grammar or attribute error (also duplicate command ids on
/// one deputy, duplicate script names, and scripts naming unknown commands, groups or scripts,
/// or calling themselves through run_script).
Config ParseConfig(const std::string& text, const std::string& origin = "<config>");

/// Reads and parses a config file; ConfigError if it cannot be read.
Config LoadConfigFile(const std::string& path);

/// True if a command in group `group` belongs to group target `target` ("a" matches "a" and
/// "a/b", not "ab").
bool GroupMatches(const std::string& group, const std::string& target);

}  // namespace evp::procman
