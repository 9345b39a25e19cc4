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

YAML::Node LoadConfigWithOverrides(const std::string& config_file, const YAML::Node& overrides) {
  YAML::Node node =
      config_file.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(config_file);
  if (!node.IsMap()) throw ConfigError(config_file + ": expected a map");
  if (!overrides || !overrides.IsMap()) return node;
  for (const auto& kv : overrides) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      if (!node[key] || node[key].IsNull()) node[key] = YAML::Node(YAML::NodeType::Map);
      if (!node[key].IsMap()) throw ConfigError(config_file + ": '" + key + "' must be a map");
      for (const auto& inner : kv.second) node[key][inner.first.as<std::string>()] = inner.second;
    } else {
      node[key] = kv.second;
    }
  }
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
