#pragma once
/// A minimal JSON object writer for result files (flat fields, numbers, strings, arrays).

#include <string>
#include <vector>

namespace evp::eval {

/// Builds one JSON object, fields in insertion order. Non-finite numbers are written as null.
class JsonObject {
 public:
  JsonObject& Add(const std::string& key, double value);
  JsonObject& Add(const std::string& key, long long value);
  JsonObject& Add(const std::string& key, std::size_t value) { return Add(key, (long long)value); }
  JsonObject& Add(const std::string& key, int value) { return Add(key, (long long)value); }
  JsonObject& Add(const std::string& key, const std::string& value);
  JsonObject& Add(const std::string& key, const char* value) {
    return Add(key, std::string(value));
  }
  JsonObject& Add(const std::string& key, const std::vector<double>& values);
  JsonObject& AddRaw(const std::string& key, const std::string& json);
  /// The object, pretty-printed with two-space indentation.
  std::string Str() const;

 private:
  std::vector<std::pair<std::string, std::string>> fields_;
};

/// A JSON string literal (quoted, escaped).
std::string JsonString(const std::string& s);
/// A JSON number (17 significant digits) or null.
std::string JsonNumber(double v);

}  // namespace evp::eval
