#include "evp/procman/config.h"

#include <cctype>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace evp::procman {

ConfigParseError::ConfigParseError(const std::string& origin, int line, int column,
                                   const std::string& what)
    : ConfigError(origin + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
                  what),
      line_(line),
      column_(column) {}

const Script* Config::FindScript(const std::string& name) const {
  for (const Script& s : scripts) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

bool GroupMatches(const std::string& group, const std::string& target) {
  if (target.empty()) return true;
  if (group.size() < target.size() || group.compare(0, target.size(), target) != 0) return false;
  return group.size() == target.size() || group[target.size()] == '/';
}

namespace {

struct Token {
  enum class Type { kString, kInteger, kIdent, kPunct, kEnd };
  Type type = Type::kEnd;
  std::string text;  // string value (escapes resolved), digits, identifier or punctuation
  int line = 1;
  int column = 1;
};

std::string Describe(const Token& t) {
  switch (t.type) {
    case Token::Type::kString: return "string \"" + t.text + "\"";
    case Token::Type::kInteger: return "integer " + t.text;
    case Token::Type::kIdent: return "'" + t.text + "'";
    case Token::Type::kPunct: return "'" + t.text + "'";
    case Token::Type::kEnd: return "end of file";
  }
  return "?";
}

/// Splits the text into tokens, tracking line and column.
class Lexer {
 public:
  Lexer(const std::string& text, const std::string& origin) : text_(text), origin_(origin) {}

  std::vector<Token> Run() {
    std::vector<Token> tokens;
    while (true) {
      SkipSpaceAndComments();
      Token t;
      t.line = line_;
      t.column = column_;
      if (pos_ >= text_.size()) {
        t.type = Token::Type::kEnd;
        tokens.push_back(t);
        return tokens;
      }
      const char c = text_[pos_];
      if (c == '"') {
        t.type = Token::Type::kString;
        t.text = ReadString(t);
      } else if (std::isdigit(static_cast<unsigned char>(c))) {
        t.type = Token::Type::kInteger;
        while (pos_ < text_.size() && std::isdigit(static_cast<unsigned char>(text_[pos_]))) {
          t.text += Advance();
        }
        if (pos_ < text_.size() && IsIdentChar(text_[pos_])) {
          throw ConfigParseError(origin_, t.line, t.column,
                                 "malformed integer '" + t.text + text_[pos_] + "...'");
        }
      } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
        t.type = Token::Type::kIdent;
        while (pos_ < text_.size() && IsIdentChar(text_[pos_])) t.text += Advance();
      } else if (c == '{' || c == '}' || c == '=' || c == ';') {
        t.type = Token::Type::kPunct;
        t.text = std::string(1, Advance());
      } else {
        std::string shown = std::isprint(static_cast<unsigned char>(c))
                                ? std::string(1, c)
                                : "\\x" + ToHex(static_cast<unsigned char>(c));
        throw ConfigParseError(origin_, line_, column_, "unexpected character '" + shown + "'");
      }
      tokens.push_back(t);
    }
  }

 private:
  static bool IsIdentChar(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  }
  static std::string ToHex(unsigned char c) {
    const char* digits = "0123456789abcdef";
    return std::string{digits[c >> 4], digits[c & 15]};
  }

  char Advance() {
    const char c = text_[pos_++];
    if (c == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    return c;
  }

  void SkipSpaceAndComments() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n') Advance();
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        Advance();
      } else {
        return;
      }
    }
  }

  std::string ReadString(const Token& start) {
    Advance();  // opening quote
    std::string out;
    while (true) {
      if (pos_ >= text_.size()) {
        throw ConfigParseError(origin_, start.line, start.column, "unterminated string");
      }
      const int line = line_, column = column_;
      const char c = Advance();
      if (c == '"') return out;
      if (c == '\n') {
        throw ConfigParseError(origin_, line, column,
                               "newline inside a string (string started at line " +
                                   std::to_string(start.line) + ", column " +
                                   std::to_string(start.column) + ")");
      }
      if (c == '\\') {
        if (pos_ >= text_.size()) {
          throw ConfigParseError(origin_, start.line, start.column, "unterminated string");
        }
        if (text_[pos_] == '\n') {
          throw ConfigParseError(origin_, line_, column_, "newline inside a string");
        }
        const char e = Advance();
        switch (e) {
          case 'n': out += '\n'; break;
          case 'r': out += '\r'; break;
          case 't': out += '\t'; break;
          default: out += e; break;
        }
        continue;
      }
      out += c;
    }
  }

  const std::string& text_;
  const std::string& origin_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int column_ = 1;
};

bool IsTrueString(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s == "true" || s == "yes";
}

/// Recursive-descent parser over the token list.
class Parser {
 public:
  Parser(std::vector<Token> tokens, const std::string& origin)
      : tokens_(std::move(tokens)), origin_(origin) {}

  Config Run() {
    while (Peek().type != Token::Type::kEnd) {
      const Token& t = Peek();
      if (IsIdent(t, "cmd")) {
        ParseCmd("");
      } else if (IsIdent(t, "group")) {
        ParseGroup("");
      } else if (IsIdent(t, "script")) {
        ParseScript();
      } else {
        Fail(t, "expected 'cmd', 'group' or 'script', found " + Describe(t));
      }
    }
    Validate();
    return std::move(config_);
  }

 private:
  static bool IsIdent(const Token& t, const char* word) {
    return t.type == Token::Type::kIdent && t.text == word;
  }
  static bool IsPunct(const Token& t, const char* p) {
    return t.type == Token::Type::kPunct && t.text == p;
  }
  const Token& Peek() const { return tokens_[pos_]; }
  const Token& Next() {
    const Token& t = tokens_[pos_];
    if (t.type != Token::Type::kEnd) ++pos_;
    return t;
  }
  [[noreturn]] void Fail(const Token& t, const std::string& what) const {
    throw ConfigParseError(origin_, t.line, t.column, what);
  }
  const Token& ExpectPunct(const char* p, const std::string& context) {
    const Token& t = Next();
    if (!IsPunct(t, p)) {
      Fail(t, std::string("expected '") + p + "' " + context + ", found " + Describe(t));
    }
    return t;
  }
  const Token& ExpectString(const std::string& context) {
    const Token& t = Next();
    if (t.type != Token::Type::kString) {
      Fail(t, "expected a quoted string " + context + ", found " + Describe(t));
    }
    return t;
  }
  const Token& ExpectInteger(const std::string& context) {
    const Token& t = Next();
    if (t.type != Token::Type::kInteger) {
      Fail(t, "expected an integer " + context + ", found " + Describe(t));
    }
    return t;
  }
  int ToInt(const Token& t, const std::string& what) const {
    if (t.text.size() > 9) Fail(t, what + " is too large: " + t.text);
    return std::stoi(t.text);
  }

  void ParseCmd(const std::string& group_path) {
    const Token& kw = Next();  // "cmd"
    const Token& name = ExpectString("(the command id) after 'cmd'");
    if (name.text.empty()) Fail(name, "empty command id");
    if (name.text.find('/') != std::string::npos) {
      Fail(name, "command id \"" + name.text + "\" must not contain '/'");
    }
    ExpectPunct("{", "after the command id");
    CommandSpec cmd;
    cmd.id = name.text;
    cmd.line = kw.line;
    cmd.column = kw.column;
    std::set<std::string> seen;
    bool have_exec = false;
    bool have_deputy = false;
    while (!IsPunct(Peek(), "}")) {
      const Token& key = Next();
      if (key.type != Token::Type::kIdent) {
        Fail(key, "expected an attribute name or '}' in cmd \"" + cmd.id + "\", found " +
                      Describe(key));
      }
      ExpectPunct("=", "after attribute '" + key.text + "'");
      const Token& value = Next();
      if (value.type != Token::Type::kString && value.type != Token::Type::kInteger) {
        Fail(value, "expected a quoted string or an integer as the value of '" + key.text +
                        "', found " + Describe(value));
      }
      ExpectPunct(";", "after the attribute value");
      if (!seen.insert(key.text).second) Fail(key, "attribute '" + key.text + "' given twice");
      const bool is_string = value.type == Token::Type::kString;
      const std::string& k = key.text;
      if (k == "exec") {
        if (!is_string) Fail(value, "'exec' must be a quoted string");
        if (value.text.find_first_not_of(" \t\n\r") == std::string::npos) {
          Fail(value, "'exec' is empty");
        }
        cmd.exec = value.text;
        have_exec = true;
      } else if (k == "deputy" || k == "host") {
        if (!is_string) Fail(value, "'" + k + "' must be a quoted string");
        if (have_deputy) Fail(key, "both 'deputy' and 'host' given ('host' is an alias)");
        cmd.deputy = value.text;
        have_deputy = true;
      } else if (k == "auto_respawn") {
        if (!is_string) Fail(value, "'auto_respawn' must be a quoted string (\"true\" or \"false\")");
        cmd.auto_respawn = IsTrueString(value.text);
      } else if (k == "group") {
        if (!is_string) Fail(value, "'group' must be a quoted string");
        cmd.group = value.text;
      } else if (k == "stop_signal") {
        if (is_string) Fail(value, "'stop_signal' must be an unquoted integer");
        const int sig = ToInt(value, "stop_signal");
        if (sig < 1 || sig > 64) Fail(value, "'stop_signal' must be a signal number in [1, 64]");
        cmd.stop_signal = sig;
      } else if (k == "stop_time_allowed") {
        if (is_string) Fail(value, "'stop_time_allowed' must be an unquoted integer (seconds)");
        const int s = ToInt(value, "stop_time_allowed");
        if (s < 1) Fail(value, "'stop_time_allowed' must be >= 1 second");
        cmd.stop_time_allowed_s = s;
      } else {
        Fail(key, "unknown attribute '" + k +
                      "' (known: exec, deputy, host, auto_respawn, group, stop_signal, "
                      "stop_time_allowed)");
      }
    }
    const Token& close = Next();  // "}"
    if (!have_exec) Fail(close, "cmd \"" + cmd.id + "\" has no 'exec' attribute");
    if (!group_path.empty()) cmd.group = group_path;
    config_.commands.push_back(std::move(cmd));
  }

  void ParseGroup(const std::string& parent) {
    Next();  // "group"
    const Token& name = ExpectString("(the group name) after 'group'");
    if (name.text.empty()) Fail(name, "empty group name");
    if (name.text.find('/') != std::string::npos) {
      Fail(name, "group name \"" + name.text + "\" must not contain '/'");
    }
    const std::string path = parent.empty() ? name.text : parent + "/" + name.text;
    ExpectPunct("{", "after the group name");
    while (!IsPunct(Peek(), "}")) {
      const Token& t = Peek();
      if (IsIdent(t, "cmd")) {
        ParseCmd(path);
      } else if (IsIdent(t, "group")) {
        ParseGroup(path);
      } else {
        Fail(t, "expected 'cmd', 'group' or '}' in group \"" + path + "\", found " + Describe(t));
      }
    }
    Next();
  }

  WaitStatus ParseStatusString(const std::string& context) {
    const Token& t = ExpectString(context);
    if (t.text == "running") return WaitStatus::kRunning;
    if (t.text == "stopped") return WaitStatus::kStopped;
    Fail(t, "expected \"running\" or \"stopped\", found \"" + t.text + "\"");
  }

  void ParseTarget(ScriptAction* a, bool allow_everything) {
    const Token& t = Next();
    if (allow_everything && IsIdent(t, "everything")) {
      a->target = ScriptAction::Target::kEverything;
    } else if (IsIdent(t, "cmd") || IsIdent(t, "group")) {
      a->target = t.text == "cmd" ? ScriptAction::Target::kCmd : ScriptAction::Target::kGroup;
      a->name = ExpectString("after '" + t.text + "'").text;
    } else {
      Fail(t, std::string("expected ") + (allow_everything ? "'everything', " : "") +
                  "'cmd' or 'group', found " + Describe(t));
    }
  }

  void ParseScript() {
    const Token& kw = Next();  // "script"
    Script script;
    script.line = kw.line;
    script.column = kw.column;
    const Token& name = ExpectString("(the script name) after 'script'");
    if (name.text.empty()) Fail(name, "empty script name");
    script.name = name.text;
    ExpectPunct("{", "after the script name");
    while (!IsPunct(Peek(), "}")) {
      const Token& t = Next();
      ScriptAction a;
      a.line = t.line;
      a.column = t.column;
      if (IsIdent(t, "start") || IsIdent(t, "stop") || IsIdent(t, "restart")) {
        a.kind = t.text == "start"  ? ScriptAction::Kind::kStart
                 : t.text == "stop" ? ScriptAction::Kind::kStop
                                    : ScriptAction::Kind::kRestart;
        ParseTarget(&a, true);
        if (IsIdent(Peek(), "wait")) {
          Next();
          a.wait = ParseStatusString("after 'wait'");
        }
      } else if (IsIdent(t, "wait")) {
        if (IsIdent(Peek(), "ms")) {
          Next();
          a.kind = ScriptAction::Kind::kWaitMs;
          a.wait_ms = ToInt(ExpectInteger("(milliseconds) after 'wait ms'"), "wait ms");
        } else {
          a.kind = ScriptAction::Kind::kWaitStatus;
          ParseTarget(&a, false);
          const Token& st = Next();
          if (!IsIdent(st, "status")) Fail(st, "expected 'status', found " + Describe(st));
          a.wait = ParseStatusString("after 'status'");
        }
      } else if (IsIdent(t, "run_script")) {
        a.kind = ScriptAction::Kind::kRunScript;
        a.name = ExpectString("(the script name) after 'run_script'").text;
      } else {
        Fail(t, "expected a script action (start, stop, restart, wait, run_script) or '}' in "
                "script \"" + script.name + "\", found " + Describe(t));
      }
      ExpectPunct(";", "at the end of the action");
      script.actions.push_back(std::move(a));
    }
    Next();
    config_.scripts.push_back(std::move(script));
  }

  void Validate() const {
    std::map<std::pair<std::string, std::string>, const CommandSpec*> ids;
    for (const CommandSpec& c : config_.commands) {
      auto [it, inserted] = ids.emplace(std::make_pair(c.deputy, c.id), &c);
      if (!inserted) {
        throw ConfigParseError(origin_, c.line, c.column,
                               "duplicate command id \"" + c.id + "\" on deputy \"" + c.deputy +
                                   "\" (first at line " + std::to_string(it->second->line) + ")");
      }
    }
    std::map<std::string, const Script*> scripts;
    for (const Script& s : config_.scripts) {
      auto [it, inserted] = scripts.emplace(s.name, &s);
      if (!inserted) {
        throw ConfigParseError(origin_, s.line, s.column,
                               "duplicate script \"" + s.name + "\" (first at line " +
                                   std::to_string(it->second->line) + ")");
      }
    }
    for (const Script& s : config_.scripts) {
      for (const ScriptAction& a : s.actions) {
        if (a.kind == ScriptAction::Kind::kRunScript) {
          if (!scripts.count(a.name)) {
            throw ConfigParseError(origin_, a.line, a.column, "unknown script \"" + a.name + "\"");
          }
        } else if (a.target == ScriptAction::Target::kCmd && a.kind != ScriptAction::Kind::kWaitMs) {
          bool found = false;
          for (const CommandSpec& c : config_.commands) found = found || c.id == a.name;
          if (!found) {
            throw ConfigParseError(origin_, a.line, a.column, "unknown command \"" + a.name + "\"");
          }
        } else if (a.target == ScriptAction::Target::kGroup &&
                   a.kind != ScriptAction::Kind::kWaitMs) {
          bool found = false;
          for (const CommandSpec& c : config_.commands) found = found || GroupMatches(c.group, a.name);
          if (!found) {
            throw ConfigParseError(origin_, a.line, a.column, "unknown group \"" + a.name + "\"");
          }
        }
      }
    }
    // run_script cycles: depth-first search over the call graph.
    std::map<std::string, int> state;  // 0 unvisited, 1 on stack, 2 done
    std::function<void(const Script&)> visit = [&](const Script& s) {
      state[s.name] = 1;
      for (const ScriptAction& a : s.actions) {
        if (a.kind != ScriptAction::Kind::kRunScript) continue;
        const Script& callee = *scripts.at(a.name);
        if (state[callee.name] == 1) {
          throw ConfigParseError(origin_, a.line, a.column,
                                 "run_script \"" + a.name + "\" makes script \"" + s.name +
                                     "\" call itself");
        }
        if (state[callee.name] == 0) visit(callee);
      }
      state[s.name] = 2;
    };
    for (const Script& s : config_.scripts) {
      if (state[s.name] == 0) visit(s);
    }
  }

  std::vector<Token> tokens_;
  const std::string& origin_;
  std::size_t pos_ = 0;
  Config config_;
};

}  // namespace

Config ParseConfig(const std::string& text, const std::string& origin) {
  Lexer lexer(text, origin);
  Parser parser(lexer.Run(), origin);
  return parser.Run();
}

Config LoadConfigFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot read procman config '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseConfig(ss.str(), path);
}

}  // namespace evp::procman
