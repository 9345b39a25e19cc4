#pragma once
/// Options structs, read strictly from YAML and printed back.
///
/// An options struct lists its fields once, and reading, printing and checking all use that list:
///
///   struct CameraOptions {
///     double fps = 30.0;        ///< frames per second
///     std::string source = "";  ///< what to read
///     template <class V> void Fields(V& v) { v("fps", fps, "Hz"); v("source", source, ""); }
///     void Check() const { EVP_CONFIG_CHECK(fps > 0, "fps must be > 0"); }
///   };
///
/// Unknown keys are errors (with line and column), absent keys keep their defaults, nested
/// structs with their own Fields() become nested maps.

#include <yaml-cpp/yaml.h>

#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace evp {

/// Error in user-supplied configuration (a file, a command line, a command message).
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws ConfigError(msg) unless cond. For user input; programmer bugs use assert/abort.
#define EVP_CONFIG_CHECK(cond, msg)                                   \
  do {                                                                \
    if (!(cond)) throw ::evp::ConfigError(std::string("invalid option: ") + (msg)); \
  } while (0)

/// Loads a YAML file; throws ConfigError naming the file, line and column on a parse error.
YAML::Node LoadYamlFile(const std::string& path);

/// Parses YAML text; `origin` names it in error messages.
YAML::Node ParseYaml(const std::string& text, const std::string& origin);

namespace detail {

template <class T, class = void>
struct HasFields : std::false_type {};
template <class T>
struct HasFields<T, std::void_t<decltype(std::declval<T&>().Fields(std::declval<int&>()))>>
    : std::true_type {};

template <class T>
struct IsVector : std::false_type {};
template <class T>
struct IsVector<std::vector<T>> : std::true_type {};

std::string Where(const YAML::Node& node);

template <class T>
void Convert(const YAML::Node& node, const std::string& path, T* out);

/// Reads fields from a YAML map, remembering which keys were used.
class Reader {
 public:
  Reader(const YAML::Node& node, std::string path) : node_(node), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) {
      throw ConfigError(path_ + ": expected a map" + Where(node_));
    }
  }
  template <class T>
  void operator()(const char* key, T& value, const char* /*unit*/) {
    used_.push_back(key);
    if (!node_ || node_.IsNull()) return;
    const YAML::Node child = node_[key];
    if (!child) return;
    Convert(child, path_.empty() ? key : path_ + "." + key, &value);
  }
  /// Throws ConfigError for every key of the map no field consumed.
  void Finish() const;

 private:
  YAML::Node node_;
  std::string path_;
  std::vector<std::string> used_;
};

template <class T>
void Convert(const YAML::Node& node, const std::string& path, T* out) {
  if constexpr (HasFields<T>::value) {
    Reader r(node, path);
    out->Fields(r);
    r.Finish();
  } else if constexpr (IsVector<T>::value) {
    if (!node.IsSequence()) throw ConfigError(path + ": expected a list" + Where(node));
    out->clear();
    for (std::size_t i = 0; i < node.size(); ++i) {
      typename T::value_type v{};
      Convert(node[i], path + "[" + std::to_string(i) + "]", &v);
      out->push_back(v);
    }
  } else {
    if (!node.IsScalar()) throw ConfigError(path + ": expected a value" + Where(node));
    try {
      if constexpr (std::is_same_v<T, bool>) {
        *out = node.as<bool>();
      } else {
        *out = node.as<T>();
      }
    } catch (const YAML::Exception&) {
      throw ConfigError(path + ": cannot read '" + node.Scalar() + "' as the expected type" +
                        Where(node));
    }
  }
}

/// Writes fields as YAML.
class Writer {
 public:
  explicit Writer(YAML::Emitter& out) : out_(out) {}
  template <class T>
  void operator()(const char* key, const T& value, const char* unit) {
    out_ << YAML::Key << key << YAML::Value;
    Emit(value);
    if (unit && *unit) out_ << YAML::Comment(unit);
  }

 private:
  template <class T>
  void Emit(const T& value) {
    if constexpr (HasFields<T>::value) {
      out_ << YAML::BeginMap;
      const_cast<T&>(value).Fields(*this);
      out_ << YAML::EndMap;
    } else if constexpr (IsVector<T>::value) {
      out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& v : value) Emit(v);
      out_ << YAML::EndSeq;
    } else {
      out_ << value;
    }
  }
  YAML::Emitter& out_;
};

}  // namespace detail

/// Fills `options` from a YAML map (absent keys keep their defaults), then calls Check().
/// Throws ConfigError on unknown keys, wrong types, or a failed Check().
template <class T>
void ReadOptions(const YAML::Node& node, const std::string& path, T* options) {
  detail::Reader r(node, path);
  options->Fields(r);
  r.Finish();
  options->Check();
}

/// Reads options of type T from a YAML file (see ReadOptions).
template <class T>
T LoadOptionsFile(const std::string& path) {
  T options;
  ReadOptions(LoadYamlFile(path), path, &options);
  return options;
}

/// Loads `config_file` ("" = an empty map) and lays the command-line `overrides` over it (a
/// map; a nested map overrides key by key, e.g. {transport: {lcm_url: ...}}). Throws
/// ConfigError if the file cannot be read or is not a map.
YAML::Node LoadConfigWithOverrides(const std::string& config_file, const YAML::Node& overrides);

/// What a program's main does with --config FILE and its flags: LoadConfigWithOverrides, then
/// ReadOptions (unknown keys are errors, Check() is called).
template <class T>
void ReadConfigWithOverrides(const std::string& config_file, const YAML::Node& overrides,
                             T* options) {
  ReadOptions(LoadConfigWithOverrides(config_file, overrides), "", options);
}

/// The options as YAML text, with units as comments: what programs print at start-up.
template <class T>
std::string OptionsToYaml(const T& options) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  detail::Writer w(out);
  const_cast<T&>(options).Fields(w);
  out << YAML::EndMap;
  return out.c_str();
}

}  // namespace evp
