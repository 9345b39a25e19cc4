#pragma once
/// The command line of an EVP program: the flags every program has (--config FILE,
/// --log-level L, --print-config, -h/--help) and the program's own flags, each of which
/// overrides one key of its YAML options ("--lcm-url" -> "transport.lcm_url"). Flags override
/// the config file; unknown options and missing values are ConfigErrors.
///
///   evp::CommandLine cli("evp-record", kUsage);
///   cli.Value("--dir", "dir");
///   cli.Value("--lcm-url", "transport.lcm_url");
///   cli.Switch("--disabled", "start_enabled", false);
///   if (auto code = cli.Setup(argc, argv, &options)) return *code;   // parse, load, print
///   // or by hand: cli.Parse(...) == kHelp -> usage printed; cli.Load(&options): file + flags

#include <yaml-cpp/yaml.h>

#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "evp/common/log.h"
#include "evp/common/options.h"

namespace evp {

/// The text form of PrintEffectiveConfig (stdout, flushed).
void PrintEffectiveConfigText(const std::string& program, const std::string& yaml);

/// Prints "# <program> effective config" and the options as YAML with units (start-up banner).
template <class T>
void PrintEffectiveConfig(const std::string& program, const T& options) {
  PrintEffectiveConfigText(program, OptionsToYaml(options));
}

/// See the file comment.
class CommandLine {
 public:
  /// What Parse found: run the program, or the usage was printed (exit 0).
  enum Outcome { kRun, kHelp };
  /// Turns a flag's value into overrides (for flags that set several keys).
  using Apply = std::function<void(const std::string& value, YAML::Node* overrides)>;

  /// `program` prefixes messages; `usage` is printed by --help.
  CommandLine(std::string program, std::string usage);

  /// `flag VALUE` sets the option at `key_path` (dot-separated sections) to VALUE.
  void Value(const std::string& flag, const std::string& key_path);
  /// `flag` (no value) sets the boolean option at `key_path` to `value`.
  void Switch(const std::string& flag, const std::string& key_path, bool value = true);
  /// `flag VALUE` handled by `apply`, which may throw ConfigError for a malformed VALUE.
  void Custom(const std::string& flag, Apply apply);

  /// Parses argv[1..argc). Throws ConfigError on an unknown option or a missing value.
  Outcome Parse(int argc, const char* const* argv);

  /// Loads the config file (if any) with the flags applied into `options` (unknown keys are
  /// errors, Check() is called). Throws ConfigError.
  template <class T>
  void Load(T* options) const {
    try {
      ReadConfigWithOverrides(config_file_, overrides_, options);
    } catch (const ConfigError& e) {
      throw ConfigError(WithConfigFile(e.what()));
    }
  }

  /// What most mains do first: Parse, InitLogging, Load, PrintEffectiveConfig. Returns the
  /// exit code when main should return at once (0 after --help or --print-config, 2 after a
  /// configuration error, which is printed), or nullopt to go on.
  template <class T>
  std::optional<int> Setup(int argc, const char* const* argv, T* options) {
    try {
      if (Parse(argc, argv) == kHelp) return 0;
      InitLogging(program_, log_level_);
      Load(options);
    } catch (const ConfigError& e) {
      std::cerr << program_ << ": " << e.what() << "\n";
      return 2;
    }
    PrintEffectiveConfig(program_, *options);
    if (print_config_) return 0;
    return std::nullopt;
  }

  const std::string& program() const { return program_; }
  const std::string& config_file() const { return config_file_; }
  const std::string& log_level() const { return log_level_; }
  bool print_config() const { return print_config_; }
  /// The overrides the flags produced (a YAML map, possibly nested).
  const YAML::Node& overrides() const { return overrides_; }

  /// Sets `key_path` (dot-separated) in the map `root` to `value`, creating sections.
  static void SetPath(YAML::Node* root, const std::string& key_path, const YAML::Node& value);

 private:
  struct Flag {
    std::string name;
    bool takes_value;
    Apply apply;
  };
  void Add(Flag flag);
  /// `message` prefixed with the config file's name unless it already names it.
  std::string WithConfigFile(const std::string& message) const;

  std::string program_;
  std::string usage_;
  std::vector<Flag> flags_;
  std::string config_file_;
  std::string log_level_ = "info";
  bool print_config_ = false;
  YAML::Node overrides_{YAML::NodeType::Map};
};

}  // namespace evp
