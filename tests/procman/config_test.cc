#include "evp/procman/config.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "evp/procman/sheriff_core.h"

namespace evp::procman {
namespace {

const CommandSpec* FindCmd(const Config& c, const std::string& id) {
  for (const CommandSpec& s : c.commands) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

TEST(ConfigParser, SpecExample) {
  const Config c = ParseConfig(R"(
group "drivers" {
    cmd "camera" { deputy = "drone"; exec = "evp-camera --config config/camera.yaml"; auto_respawn = "true"; }
}
cmd "logger" { deputy = "base"; exec = "lcm-logger -i -s logs/evp"; stop_signal = 15; stop_time_allowed = 3; }
script "start-all" { start group "drivers" wait "running"; wait ms 500; start cmd "logger"; }
)");
  ASSERT_EQ(c.commands.size(), 2u);
  const CommandSpec& cam = c.commands[0];
  EXPECT_EQ(cam.id, "camera");
  EXPECT_EQ(cam.deputy, "drone");
  EXPECT_EQ(cam.group, "drivers");
  EXPECT_EQ(cam.exec, "evp-camera --config config/camera.yaml");
  EXPECT_TRUE(cam.auto_respawn);
  EXPECT_EQ(cam.stop_signal, 2);
  EXPECT_EQ(cam.stop_time_allowed_s, 7);
  EXPECT_EQ(cam.line, 3);
  const CommandSpec& log = c.commands[1];
  EXPECT_EQ(log.group, "");
  EXPECT_FALSE(log.auto_respawn);
  EXPECT_EQ(log.stop_signal, 15);
  EXPECT_EQ(log.stop_time_allowed_s, 3);
  ASSERT_EQ(c.scripts.size(), 1u);
  const Script& s = c.scripts[0];
  EXPECT_EQ(s.name, "start-all");
  ASSERT_EQ(s.actions.size(), 3u);
  EXPECT_EQ(s.actions[0].kind, ScriptAction::Kind::kStart);
  EXPECT_EQ(s.actions[0].target, ScriptAction::Target::kGroup);
  EXPECT_EQ(s.actions[0].name, "drivers");
  EXPECT_EQ(s.actions[0].wait, WaitStatus::kRunning);
  EXPECT_EQ(s.actions[1].kind, ScriptAction::Kind::kWaitMs);
  EXPECT_EQ(s.actions[1].wait_ms, 500);
  EXPECT_EQ(s.actions[2].target, ScriptAction::Target::kCmd);
  EXPECT_EQ(s.actions[2].wait, WaitStatus::kNone);
}

// The examples of the real procman's documentation (doc/content/config_file.md) and its
// test/test.cfg, in the older `host` dialect.
TEST(ConfigParser, RealProcmanDocumentationExamples) {
  const Config simple = ParseConfig(R"(
# a hash mark indicates a comment.

# commands can be listed individually.  This command will have ID "web-browser".
cmd "web-browser" {
    # When started from procman, the executable named "firefox" is invoked.
    exec = "firefox";
    # The command is assigned to the deputy specified by the "host" attribute.
    host = "deputy_name";
}

# Commands can be grouped.  This group is named "shells"
group "shells" {
    cmd "terminal 1" {
        exec = "xterm";
        host = "deputy_name";
    }
    cmd "terminal 2" {
        exec = "rxvt";
        host = "deputy_name";
    }
    # more commands in "group_name_0" here.
}
# more groups...
)");
  ASSERT_EQ(simple.commands.size(), 3u);
  EXPECT_EQ(simple.commands[0].deputy, "deputy_name");
  EXPECT_EQ(simple.commands[1].id, "terminal 1");
  EXPECT_EQ(simple.commands[2].group, "shells");

  const Config attrs = ParseConfig(R"(
cmd "MATLAB" {
    # Start MATLAB and have it run the script 'run_my_robot.m'
    exec = "matlab -nodisplay -r run_my_robot";

    # Run it on deputy name
    host = "deputy_name";

    # MATLAB may not exit on SIGINT, but does respond to SIGTERM.
    stop_signal = 15;

    # may need a little extra time to exit cleanly..
    stop_time_allowed = 20;
}
cmd "hardware interface" {
    exec = "hardware_driver";
    host = "deputy_name";
    # Automatically restart this command if it crashes.
    auto_respawn = "true";
}
cmd "terminal" {
    # runs 'xterm' and set the environment variable 'DISPLAY' to the value ':1.0'
    exec = "DISPLAY=:1.0  xterm";
    host = "deputy_name";
}
cmd "list home directory" {
    exec = "ls ${HOME}";
    host = "deputy_name";
}
)");
  ASSERT_EQ(attrs.commands.size(), 4u);
  EXPECT_EQ(attrs.commands[0].stop_signal, 15);
  EXPECT_EQ(attrs.commands[0].stop_time_allowed_s, 20);
  EXPECT_TRUE(attrs.commands[1].auto_respawn);
  EXPECT_EQ(attrs.commands[3].exec, "ls ${HOME}");

  const Config nested = ParseConfig(R"(
group "group_name" {
    group "subgroup_a" {
        group "subsubgroup_0" {
            # Command specifiers...
            cmd "terminal" {
                exec = "xterm";
                host = "deputy_name";
            }
        }
        cmd "web browser" {
            exec = "firefox";
            host = "other_deputy";
        }
    }
}
group "hardware drivers" {
    group "cameras" {
        cmd "left camera" { exec = "left_camera"; host = "robot"; }
        cmd "right camera" { exec = "right_camera"; host = "robot"; }
    }
}
script "go" {
    start group "hardware drivers/cameras";
}
)");
  ASSERT_EQ(nested.commands.size(), 4u);
  EXPECT_EQ(nested.commands[0].group, "group_name/subgroup_a/subsubgroup_0");
  EXPECT_EQ(nested.commands[1].group, "group_name/subgroup_a");
  EXPECT_EQ(nested.commands[1].deputy, "other_deputy");
  EXPECT_EQ(nested.commands[2].group, "hardware drivers/cameras");

  const Config script = ParseConfig(R"(
cmd "load configuration" {
    # This command loads the robot configuration, and then exits.
    exec = "configure_robot";
    host = "robot";
}
cmd "hardware interface" {
    exec = "hw_interface";
    host = "robot";
}
group "planning and perception" {
    cmd "planner" {
        exec = "planner";
        host = "robot";
    }
    cmd "perception" {
        exec = "perception";
        host = "robot";
    }
}

script "go" {
    # Start the 'load configuration' command, and then pause the script until
    # the command exits.
    start cmd "load configuration" wait "stopped";

    # Now start the hardware interface processes
    start cmd "hardware interface";

    # wait 1000 milliseconds
    wait ms 1000;

    # Start all of the commands in the group 'planning and perception'
    start group "planning and perception";
}
script "stopper" {
    stop cmd "planner";
    stop group "planning and perception" wait "stopped";
    wait cmd "planner" status "stopped";
    wait group "planning and perception" status "running";
    restart cmd "hardware interface" wait "running";
    run_script "go";
}
)");
  ASSERT_EQ(script.scripts.size(), 2u);
  const Script& go = script.scripts[0];
  ASSERT_EQ(go.actions.size(), 4u);
  EXPECT_EQ(go.actions[0].wait, WaitStatus::kStopped);
  EXPECT_EQ(go.actions[2].wait_ms, 1000);
  const Script& st = script.scripts[1];
  ASSERT_EQ(st.actions.size(), 6u);
  EXPECT_EQ(st.actions[0].kind, ScriptAction::Kind::kStop);
  EXPECT_EQ(st.actions[2].kind, ScriptAction::Kind::kWaitStatus);
  EXPECT_EQ(st.actions[2].target, ScriptAction::Target::kCmd);
  EXPECT_EQ(st.actions[2].wait, WaitStatus::kStopped);
  EXPECT_EQ(st.actions[3].target, ScriptAction::Target::kGroup);
  EXPECT_EQ(st.actions[3].wait, WaitStatus::kRunning);
  EXPECT_EQ(st.actions[4].kind, ScriptAction::Kind::kRestart);
  EXPECT_EQ(st.actions[5].kind, ScriptAction::Kind::kRunScript);
  EXPECT_EQ(st.actions[5].name, "go");

  // test/test.cfg of the real procman: escaped quotes inside exec strings.
  const Config tcfg = ParseConfig(R"(group "args_test" {
    cmd "quote-args" {
        exec = "bash -c 'echo arg0: [$0] arg1: \"$1\" arg2: [$2]' abc \"def ghi\" 'jkl mno pqr'";
        host = "localhost";
    }
}
cmd "env_var_test" {
    exec = "ABC=def GHI=\"jkl mno\" bash -c 'echo abc: [$ABC] ghi: [${GHI}]'";
    host = "localhost";
}
cmd "lcm-spy" {
    exec = "lcm-spy";
    host = "localhost";
}

script "start-all" {
    start cmd "lcm-spy" wait "running";
    start cmd "env_var_test" wait "running";
    start cmd "quote-args" wait "running";
}
)");
  ASSERT_EQ(tcfg.commands.size(), 3u);
  EXPECT_EQ(tcfg.commands[0].exec,
            "bash -c 'echo arg0: [$0] arg1: \"$1\" arg2: [$2]' abc \"def ghi\" 'jkl mno pqr'");
  EXPECT_EQ(tcfg.commands[1].exec, "ABC=def GHI=\"jkl mno\" bash -c 'echo abc: [$ABC] ghi: [${GHI}]'");
}

TEST(ConfigParser, AttributesAndDefaults) {
  const Config c = ParseConfig(
      "cmd \"a\" { exec = \"x\"; auto_respawn = \"YES\"; group = \"top\"; }\n"
      "cmd \"b\" { exec = \"x\"; auto_respawn = \"True\"; }\n"
      "cmd \"c\" { exec = \"x\"; auto_respawn = \"false\"; }\n"
      "cmd \"d\" { exec = \"x\"; auto_respawn = \"1\"; }\n"
      "group \"g\" { cmd \"e\" { exec = \"x\"; group = \"ignored\"; } }\n"
      "cmd \"f\" { exec = \"tab\\there \\\"q\\\" \\z back\\\\slash\\nnl\"; }\n");
  EXPECT_TRUE(FindCmd(c, "a")->auto_respawn);
  EXPECT_EQ(FindCmd(c, "a")->group, "top");  // top-level group attribute is kept
  EXPECT_EQ(FindCmd(c, "a")->deputy, "");     // the sheriff fills in its host name
  EXPECT_TRUE(FindCmd(c, "b")->auto_respawn);
  EXPECT_FALSE(FindCmd(c, "c")->auto_respawn);
  EXPECT_FALSE(FindCmd(c, "d")->auto_respawn);
  EXPECT_EQ(FindCmd(c, "e")->group, "g");  // the enclosing block wins
  EXPECT_EQ(FindCmd(c, "f")->exec, "tab\there \"q\" z back\\slash\nnl");
  EXPECT_TRUE(ParseConfig("").commands.empty());
  EXPECT_TRUE(ParseConfig("  # only a comment").scripts.empty());
}

TEST(ConfigParser, SameIdOnTwoDeputiesIsFine) {
  const Config c = ParseConfig(
      "cmd \"x\" { exec = \"a\"; deputy = \"d1\"; }\ncmd \"x\" { exec = \"a\"; host = \"d2\"; }\n");
  EXPECT_EQ(c.commands.size(), 2u);
}

struct BadCase {
  const char* text;
  int line;
  int column;
  const char* message;  // a part of the message
};

TEST(ConfigParser, MalformedInputsGiveLineAndColumn) {
  const BadCase cases[] = {
      {"cmd \"a\" { exec = \"x\" }", 1, 22, "expected ';'"},
      {"cmd \"a\" { exec = \"x; }", 1, 18, "unterminated string"},
      {"cmd \"a\" {\n  exec = \"x\ny\"; }", 2, 12, "newline inside a string"},
      {"cmd \"a\" { deputy = \"d\"; }", 1, 25, "no 'exec'"},
      {"cmd \"a\" { exec = \"x\"; colour = \"red\"; }", 1, 23, "unknown attribute 'colour'"},
      {"cmd \"a\" { exec = \"x\"; stop_signal = \"15\"; }", 1, 37, "unquoted integer"},
      {"cmd \"a\" { exec = \"x\"; stop_signal = 0; }", 1, 37, "[1, 64]"},
      {"cmd \"a\" { exec = \"x\"; stop_time_allowed = 0; }", 1, 43, ">= 1"},
      {"cmd \"a\" { exec = \"x\"; stop_time_allowed = 12ab; }", 1, 43, "malformed integer"},
      {"cmd \"a\" { exec = \"x\"; auto_respawn = 1; }", 1, 38, "quoted string"},
      {"cmd \"a\" { exec = 5; }", 1, 18, "'exec' must be a quoted string"},
      {"cmd \"a\" { exec = \"   \"; }", 1, 18, "empty"},
      {"cmd \"a/b\" { exec = \"x\"; }", 1, 5, "must not contain '/'"},
      {"group \"g/h\" { }", 1, 7, "must not contain '/'"},
      {"cmd \"\" { exec = \"x\"; }", 1, 5, "empty command id"},
      {"cmd a { exec = \"x\"; }", 1, 5, "expected a quoted string"},
      {"cmd \"a\" exec = \"x\"; }", 1, 9, "expected '{'"},
      {"\n\n   @", 3, 4, "unexpected character '@'"},
      {"command \"a\" { }", 1, 1, "expected 'cmd', 'group' or 'script'"},
      {"group \"g\" {\n  cmd \"a\" { exec = \"x\"; }\n", 3, 1, "end of file"},
      {"group \"g\" { script \"s\" { } }", 1, 13, "expected 'cmd', 'group' or '}'"},
      {"cmd \"a\" { exec = \"x\"; exec = \"y\"; }", 1, 23, "given twice"},
      {"cmd \"a\" { exec = \"x\"; deputy = \"p\"; host = \"q\"; }", 1, 37, "both 'deputy' and 'host'"},
      {"cmd \"a\" { exec = \"x\"; }\ncmd \"a\" { exec = \"y\"; }", 2, 1, "duplicate command id"},
      {"cmd \"a\" { exec = \"x\"; = \"y\"; }", 1, 23, "expected an attribute name"},
      {"cmd \"a\" { exec \"x\"; }", 1, 16, "expected '='"},
      {"cmd \"a\" { exec = \"x\"; }\nscript \"s\" { start cmd \"a\" wait \"sleeping\"; }", 2, 33,
       "expected \"running\" or \"stopped\""},
      {"cmd \"a\" { exec = \"x\"; }\nscript \"s\" { start cmd \"a\" }", 2, 28, "expected ';'"},
      {"script \"s\" { start \"a\"; }", 1, 20, "expected 'everything', 'cmd' or 'group'"},
      {"script \"s\" { wait ms \"100\"; }", 1, 22, "expected an integer"},
      {"script \"s\" { wait everything status \"stopped\"; }", 1, 19, "expected 'cmd' or 'group'"},
      {"cmd \"a\" { exec = \"x\"; }\nscript \"s\" { wait cmd \"a\" \"stopped\"; }", 2, 27,
       "expected 'status'"},
      {"script \"s\" { jump cmd \"a\"; }", 1, 14, "expected a script action"},
      {"script \"s\" { start cmd \"nope\"; }", 1, 14, "unknown command \"nope\""},
      {"script \"s\" { stop group \"nope\" wait \"stopped\"; }", 1, 14, "unknown group \"nope\""},
      {"script \"s\" { run_script \"t\"; }", 1, 14, "unknown script \"t\""},
      {"script \"s\" { run_script \"t\"; }\nscript \"t\" { run_script \"s\"; }", 2, 14,
       "call itself"},
      {"script \"s\" { }\nscript \"s\" { }", 2, 1, "duplicate script"},
      {"script \"\" { }", 1, 8, "empty script name"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.text);
    try {
      ParseConfig(c.text, "test.pmd");
      ADD_FAILURE() << "no error";
    } catch (const ConfigParseError& e) {
      EXPECT_EQ(e.line(), c.line) << e.what();
      EXPECT_EQ(e.column(), c.column) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
      const std::string where =
          "test.pmd:" + std::to_string(c.line) + ":" + std::to_string(c.column) + ": ";
      EXPECT_EQ(std::string(e.what()).rfind(where, 0), 0u) << e.what();
    }
  }
}

TEST(ConfigParser, MissingFileIsAConfigError) {
  EXPECT_THROW(LoadConfigFile("/nonexistent/evp.pmd"), ConfigError);
}

TEST(ConfigParser, GroupMatchesWholePathComponents) {
  EXPECT_TRUE(GroupMatches("drone", "drone"));
  EXPECT_TRUE(GroupMatches("drone/sensors", "drone"));
  EXPECT_TRUE(GroupMatches("drone/sensors", "drone/sensors"));
  EXPECT_FALSE(GroupMatches("drone2", "drone"));
  EXPECT_FALSE(GroupMatches("", "drone"));
  EXPECT_FALSE(GroupMatches("drone", "drone/sensors"));
}

// The project's own configs parse, name the EVP programs and have the scripts the README uses.
TEST(ConfigParser, ProjectConfigs) {
  const char* src = std::getenv("EVP_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  for (const char* file : {"procman/evp.pmd", "procman/evp-local.pmd"}) {
    SCOPED_TRACE(file);
    const Config c = LoadConfigFile(std::string(src) + "/" + file);
    for (const char* script : {"start-drone", "start-base", "start-all", "sim-mission", "stop-all"}) {
      EXPECT_NE(c.FindScript(script), nullptr) << script;
      EXPECT_NO_THROW(ScriptRunner(c, script)) << script;
    }
    const bool local = std::string(file).find("local") != std::string::npos;
    for (const char* id : {"camera", "flight", "slam", "recorder", "mission"}) {
      const CommandSpec* cmd = FindCmd(c, id);
      ASSERT_NE(cmd, nullptr) << id;
      EXPECT_EQ(cmd->exec.rfind("evp-", 0), 0u) << cmd->exec;
      if (local) {
        EXPECT_EQ(cmd->deputy, "localhost");
      }
    }
    if (!local) {
      EXPECT_EQ(FindCmd(c, "camera")->deputy, "drone");
      EXPECT_EQ(FindCmd(c, "camera")->group, "drone");
      EXPECT_EQ(FindCmd(c, "flight")->deputy, "drone");
      EXPECT_EQ(FindCmd(c, "slam")->deputy, "base");
      EXPECT_EQ(FindCmd(c, "slam")->group, "base");
      EXPECT_EQ(FindCmd(c, "recorder")->deputy, "base");
    }
    EXPECT_TRUE(FindCmd(c, "slam")->auto_respawn);
  }
}

}  // namespace
}  // namespace evp::procman
