#include "evp/common/command_line.h"

#include <iostream>
#include <utility>

namespace evp {

CommandLine::CommandLine(std::string program, std::string usage)
    : program_(std::move(program)), usage_(std::move(usage)) {}

void CommandLine::Add(Flag flag) {
  for (const Flag& f : flags_) {
    if (f.name == flag.name) throw ConfigError(program_ + ": flag " + flag.name + " declared twice");
  }
  flags_.push_back(std::move(flag));
}

void CommandLine::Value(const std::string& flag, const std::string& key_path) {
  Add({flag, true, [key_path](const std::string& v, YAML::Node* o) {
         SetPath(o, key_path, YAML::Node(v));
       }});
}

void CommandLine::Switch(const std::string& flag, const std::string& key_path, bool value) {
  Add({flag, false, [key_path, value](const std::string&, YAML::Node* o) {
         SetPath(o, key_path, YAML::Node(value));
       }});
}

void CommandLine::Custom(const std::string& flag, Apply apply) {
  Add({flag, true, std::move(apply)});
}

void CommandLine::SetPath(YAML::Node* root, const std::string& key_path, const YAML::Node& value) {
  if (key_path.empty()) throw ConfigError("empty option key");
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key_path.find('.', start);
    parts.push_back(key_path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  std::vector<YAML::Node> levels{*root};  // copies of a Node share it (assignment would not)
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node parent = levels.back();
    if (!parent[parts[i]] || parent[parts[i]].IsNull()) {
      parent[parts[i]] = YAML::Node(YAML::NodeType::Map);
    }
    YAML::Node next = parent[parts[i]];
    if (!next.IsMap()) {
      throw ConfigError("option '" + key_path + "': '" + parts[i] + "' is not a section");
    }
    levels.push_back(next);
  }
  levels.back()[parts.back()] = value;
}

CommandLine::Outcome CommandLine::Parse(int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw ConfigError(a + " needs a value (see --help)");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::cout << usage_ << std::flush;
      return kHelp;
    } else if (a == "--config") {
      config_file_ = value();
    } else if (a == "--log-level") {
      log_level_ = value();
    } else if (a == "--print-config") {
      print_config_ = true;
    } else {
      const Flag* flag = nullptr;
      for (const Flag& f : flags_) {
        if (f.name == a) flag = &f;
      }
      if (flag == nullptr) throw ConfigError("unknown option " + a + " (see --help)");
      flag->apply(flag->takes_value ? value() : std::string(), &overrides_);
    }
  }
  return kRun;
}

std::string CommandLine::WithConfigFile(const std::string& message) const {
  const bool flags = overrides_.size() > 0;
  if (config_file_.empty()) return flags ? "command line: " + message : message;
  if (message.find(config_file_) != std::string::npos) return message;
  return config_file_ + (flags ? " with the command-line flags: " : ": ") + message;
}

void PrintEffectiveConfigText(const std::string& program, const std::string& yaml) {
  std::cout << "# " << program << " effective config\n" << yaml << "\n" << std::flush;
}

}  // namespace evp
