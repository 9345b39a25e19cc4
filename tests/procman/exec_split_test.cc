#include "evp/procman/exec_split.h"

#include <gtest/gtest.h>

#include <map>

#include "evp/common/options.h"

namespace evp::procman {
namespace {

EnvLookup FakeEnv() {
  static const std::map<std::string, std::string> env = {
      {"HOME", "/home/pilot"}, {"EMPTY", ""}, {"SPACED", "a b"}};
  return [](const std::string& name) -> std::optional<std::string> {
    auto it = env.find(name);
    if (it == env.end()) return std::nullopt;
    return it->second;
  };
}

using Args = std::vector<std::string>;

TEST(ExecSplit, WordsAndBlanks) {
  EXPECT_EQ(SplitExec("  evp-camera   --config\tconfig/camera.yaml ", FakeEnv()).argv,
            (Args{"evp-camera", "--config", "config/camera.yaml"}));
}

TEST(ExecSplit, Quoting) {
  EXPECT_EQ(SplitExec("echo 'a  b' \"c d\" e\\ f 'x'\"y\"z", FakeEnv()).argv,
            (Args{"echo", "a  b", "c d", "e f", "xyz"}));
  EXPECT_EQ(SplitExec("echo '$HOME' \"$HOME\" \\$HOME \"\\$HOME \\\" \\\\\"", FakeEnv()).argv,
            (Args{"echo", "$HOME", "/home/pilot", "$HOME", "$HOME \" \\"}));
  EXPECT_EQ(SplitExec("echo '' \"\"", FakeEnv()).argv, (Args{"echo", "", ""}));
}

// The real procman's test/test.cfg commands.
TEST(ExecSplit, RealProcmanTestConfig) {
  const ExecLine q = SplitExec(
      "bash -c 'echo arg0: [$0] arg1: \"$1\" arg2: [$2]' abc \"def ghi\" 'jkl mno pqr'", FakeEnv());
  EXPECT_EQ(q.argv, (Args{"bash", "-c", "echo arg0: [$0] arg1: \"$1\" arg2: [$2]", "abc",
                          "def ghi", "jkl mno pqr"}));
  EXPECT_TRUE(q.env.empty());
  const ExecLine e =
      SplitExec("ABC=def GHI=\"jkl mno\" bash -c 'echo abc: [$ABC] ghi: [${GHI}]'", FakeEnv());
  ASSERT_EQ(e.env.size(), 2u);
  EXPECT_EQ(e.env[0], (std::pair<std::string, std::string>{"ABC", "def"}));
  EXPECT_EQ(e.env[1], (std::pair<std::string, std::string>{"GHI", "jkl mno"}));
  EXPECT_EQ(e.argv, (Args{"bash", "-c", "echo abc: [$ABC] ghi: [${GHI}]"}));
}

TEST(ExecSplit, EnvironmentPrefix) {
  const ExecLine l = SplitExec("DISPLAY=:1.0  xterm A=b", FakeEnv());
  ASSERT_EQ(l.env.size(), 1u);
  EXPECT_EQ(l.env[0].first, "DISPLAY");
  EXPECT_EQ(l.env[0].second, ":1.0");
  EXPECT_EQ(l.argv, (Args{"xterm", "A=b"}));  // only leading words are assignments
  // A quoted name is not an assignment; a value may be empty; later words see earlier ones.
  EXPECT_EQ(SplitExec("'A=b' prog", FakeEnv()).argv, (Args{"A=b", "prog"}));
  const ExecLine m = SplitExec("X= Y=$HOME/x prog $Y", FakeEnv());
  ASSERT_EQ(m.env.size(), 2u);
  EXPECT_EQ(m.env[0].second, "");
  EXPECT_EQ(m.env[1].second, "/home/pilot/x");
  EXPECT_EQ(m.argv, (Args{"prog", "/home/pilot/x"}));
}

TEST(ExecSplit, VariableExpansion) {
  EXPECT_EQ(SplitExec("ls ${HOME} $HOME/bin x${HOME}y $UNSET. $EMPTY $ 5$ a$-b", FakeEnv()).argv,
            (Args{"ls", "/home/pilot", "/home/pilot/bin", "x/home/pilot" "y", ".", "", "$", "5$",
                  "a$-b"}));
  // Expansion is not split into words (no shell field splitting).
  EXPECT_EQ(SplitExec("echo $SPACED", FakeEnv()).argv, (Args{"echo", "a b"}));
  EXPECT_EQ(SplitExec("echo $HOME_x", FakeEnv()).argv, (Args{"echo", ""}));
}

TEST(ExecSplit, Errors) {
  EXPECT_THROW(SplitExec("echo 'open", FakeEnv()), ConfigError);
  EXPECT_THROW(SplitExec("echo \"open", FakeEnv()), ConfigError);
  EXPECT_THROW(SplitExec("echo ${HOME", FakeEnv()), ConfigError);
  EXPECT_THROW(SplitExec("echo ${1x}", FakeEnv()), ConfigError);
  EXPECT_THROW(SplitExec("   ", FakeEnv()), ConfigError);
  EXPECT_THROW(SplitExec("A=b", FakeEnv()), ConfigError);  // no program
}

TEST(ExecSplit, ProcessEnvironment) {
  setenv("EVP_PM_TEST_VAR", "v1", 1);
  EXPECT_EQ(SplitExec("echo $EVP_PM_TEST_VAR").argv, (Args{"echo", "v1"}));
}

}  // namespace
}  // namespace evp::procman
