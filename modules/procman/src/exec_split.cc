#include "evp/procman/exec_split.h"

#include <cctype>
#include <cstdlib>
#include <map>

#include "evp/common/options.h"

namespace evp::procman {

EnvLookup ProcessEnv() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* v = std::getenv(name.c_str());
    if (!v) return std::nullopt;
    return std::string(v);
  };
}

namespace {

bool IsNameStart(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool IsNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }


class Splitter {
 public:
  Splitter(const std::string& s, const EnvLookup& env) : s_(s), env_(env) {}

  ExecLine Run() {
    ExecLine line;
    bool in_prefix = true;
    while (true) {
      while (pos_ < s_.size() && IsBlank(s_[pos_])) ++pos_;
      if (pos_ >= s_.size()) break;
      const std::size_t word_start = pos_;
      // Assignment prefix: NAME= at the start of an unquoted word.
      if (in_prefix && IsNameStart(s_[pos_])) {
        std::size_t p = pos_;
        while (p < s_.size() && IsNameChar(s_[p])) ++p;
        if (p < s_.size() && s_[p] == '=') {
          const std::string name = s_.substr(pos_, p - pos_);
          pos_ = p + 1;
          const std::string value = ReadWord();
          line.env.emplace_back(name, value);
          overrides_[name] = value;
          continue;
        }
      }
      in_prefix = false;
      pos_ = word_start;
      line.argv.push_back(ReadWord());
    }
    if (line.argv.empty()) {
      throw ConfigError("exec \"" + s_ + "\": no program to run");
    }
    return line;
  }

 private:
  static bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

  std::string Lookup(const std::string& name) const {
    auto it = overrides_.find(name);
    if (it != overrides_.end()) return it->second;
    auto v = env_(name);
    return v ? *v : std::string();
  }

  // At s_[pos_] == '$': appends the expansion and advances.
  void Expand(std::string* out) {
    ++pos_;
    if (pos_ < s_.size() && s_[pos_] == '{') {
      const std::size_t close = s_.find('}', pos_);
      if (close == std::string::npos) {
        throw ConfigError("exec \"" + s_ + "\": unterminated ${");
      }
      const std::string name = s_.substr(pos_ + 1, close - pos_ - 1);
      if (name.empty() || !IsNameStart(name[0])) {
        throw ConfigError("exec \"" + s_ + "\": bad variable name in ${" + name + "}");
      }
      for (char c : name) {
        if (!IsNameChar(c)) throw ConfigError("exec \"" + s_ + "\": bad variable name in ${" + name + "}");
      }
      *out += Lookup(name);
      pos_ = close + 1;
    } else if (pos_ < s_.size() && IsNameStart(s_[pos_])) {
      const std::size_t start = pos_;
      while (pos_ < s_.size() && IsNameChar(s_[pos_])) ++pos_;
      *out += Lookup(s_.substr(start, pos_ - start));
    } else {
      *out += '$';
    }
  }

  std::string ReadWord() {
    std::string out;
    while (pos_ < s_.size() && !IsBlank(s_[pos_])) {
      const char c = s_[pos_];
      if (c == '\'') {
        const std::size_t close = s_.find('\'', pos_ + 1);
        if (close == std::string::npos) {
          throw ConfigError("exec \"" + s_ + "\": unterminated single quote");
        }
        out += s_.substr(pos_ + 1, close - pos_ - 1);
        pos_ = close + 1;
      } else if (c == '"') {
        ++pos_;
        while (true) {
          if (pos_ >= s_.size()) {
            throw ConfigError("exec \"" + s_ + "\": unterminated double quote");
          }
          const char d = s_[pos_];
          if (d == '"') {
            ++pos_;
            break;
          }
          if (d == '\\' && pos_ + 1 < s_.size() &&
              (s_[pos_ + 1] == '"' || s_[pos_ + 1] == '\\' || s_[pos_ + 1] == '$')) {
            out += s_[pos_ + 1];
            pos_ += 2;
          } else if (d == '$') {
            Expand(&out);
          } else {
            out += d;
            ++pos_;
          }
        }
      } else if (c == '\\') {
        if (pos_ + 1 < s_.size()) out += s_[pos_ + 1];
        pos_ += 2;
      } else if (c == '$') {
        Expand(&out);
      } else {
        out += c;
        ++pos_;
      }
    }
    return out;
  }

  const std::string& s_;
  const EnvLookup& env_;
  std::size_t pos_ = 0;
  std::map<std::string, std::string> overrides_;
};

}  // namespace

ExecLine SplitExec(const std::string& exec, const EnvLookup& env) {
  Splitter s(exec, env);
  return s.Run();
}

}  // namespace evp::procman
