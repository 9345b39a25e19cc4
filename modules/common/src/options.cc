#include "evp/common/options.h"

#include <algorithm>
#include <fstream>

namespace evp {

YAML::Node LoadYamlFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseYaml(ss.str(), path);
}

YAML::Node ParseYaml(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

namespace {

// Merges the map `from` into the map `into` (recursively for sections); `where` names the
// config file in errors.
void MergeInto(YAML::Node into, const YAML::Node& from, const std::string& where,
               const std::string& prefix) {
  for (const auto& kv : from) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      if (!into[key] || into[key].IsNull()) into[key] = YAML::Node(YAML::NodeType::Map);
      if (!into[key].IsMap()) throw ConfigError(where + ": '" + prefix + key + "' must be a map");
      MergeInto(into[key], kv.second, where, prefix + key + ".");
    } else {
      into[key] = kv.second;
    }
  }
}

}  // namespace

YAML::Node LoadConfigWithOverrides(const std::string& config_file, const YAML::Node& overrides) {
  YAML::Node node =
      config_file.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(config_file);
  if (!node.IsMap()) throw ConfigError(config_file + ": expected a map");
  if (!overrides || !overrides.IsMap()) return node;
  MergeInto(node, overrides, config_file.empty() ? "flags" : config_file, "");
  return node;
}

namespace detail {

std::string Where(const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return "";
  return " (line " + std::to_string(m.line + 1) + ", column " + std::to_string(m.column + 1) + ")";
}

void Reader::Finish() const {
  if (!node_ || !node_.IsMap()) return;
  std::string unknown;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (std::find(used_.begin(), used_.end(), key) == used_.end()) {
      if (!unknown.empty()) unknown += "; ";
      unknown += "unknown key '" + (path_.empty() ? key : path_ + "." + key) + "'" +
                 Where(kv.first);
    }
  }
  if (!unknown.empty()) {
    std::string known;
    for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
    throw ConfigError(unknown + " (known keys: " + known + ")");
  }
}

}  // namespace detail
}  // namespace evp
