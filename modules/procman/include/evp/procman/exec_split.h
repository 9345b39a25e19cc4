#pragma once
/// Splits a command's `exec` string the way the deputy runs it (no shell): shell-like quoting,
/// a leading NAME=VALUE environment prefix, and $VAR / ${VAR} expansion.

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace evp::procman {

/// A split command line.
struct ExecLine {
  std::vector<std::pair<std::string, std::string>> env;  ///< leading NAME=VALUE assignments
  std::vector<std::string> argv;                          ///< program and its arguments
};

/// Looks up an environment variable: nullopt if unset.
using EnvLookup = std::function<std::optional<std::string>(const std::string&)>;

/// The process environment (getenv).
EnvLookup ProcessEnv();

/// Splits `exec`. Rules:
///  - words are separated by unquoted blanks;
///  - '...' is literal; "..." allows $VAR, ${VAR} and \" \\ \$ escapes; a backslash outside
///    quotes escapes the next character;
///  - $VAR / ${VAR} (VAR = [A-Za-z_][A-Za-z0-9_]*) expand outside single quotes, unset
///    variables to ""; a lone '$' stays '$';
///  - leading unquoted words NAME=VALUE are environment assignments (VALUE expanded); variables
///    they set are seen by later words.
/// Throws ConfigError on an unterminated quote, an unterminated ${, or no program word.
ExecLine SplitExec(const std::string& exec, const EnvLookup& env = ProcessEnv());

}  // namespace evp::procman
