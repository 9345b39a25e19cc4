#include "evp/common/options.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

namespace evp {
namespace {

struct Inner {
  int levels = 8;
  template <class V>
  void Fields(V& v) { v("levels", levels, ""); }
};

struct Opts {
  double fps = 30.0;
  std::string name = "cam";
  bool flag = false;
  std::vector<double> values = {1.0, 2.0};
  Inner inner;
  template <class V>
  void Fields(V& v) {
    v("fps", fps, "Hz");
    v("name", name, "");
    v("flag", flag, "");
    v("values", values, "");
    v("inner", inner, "");
  }
  void Check() const { EVP_CONFIG_CHECK(fps > 0, "fps must be > 0"); }
};

TEST(Options, DefaultsKeptAndValuesRead) {
  Opts o;
  ReadOptions(ParseYaml("fps: 10\ninner: {levels: 4}\nvalues: [3, 4, 5]\n", "t"), "", &o);
  EXPECT_DOUBLE_EQ(o.fps, 10.0);
  EXPECT_EQ(o.name, "cam");
  EXPECT_EQ(o.inner.levels, 4);
  EXPECT_EQ(o.values.size(), 3u);
}

TEST(Options, UnknownKeyIsAnErrorWithLine) {
  Opts o;
  try {
    ReadOptions(ParseYaml("fps: 10\nfsp: 3\n", "t"), "", &o);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'fsp' (line 2"), std::string::npos) << e.what();
  }
}

TEST(Options, UnknownNestedKeyNamesThePath) {
  Opts o;
  try {
    ReadOptions(ParseYaml("inner: {levls: 3}\n", "t"), "", &o);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("inner.levls"), std::string::npos) << e.what();
  }
}

TEST(Options, WrongTypeAndFailedCheckAndSyntax) {
  Opts o;
  EXPECT_THROW(ReadOptions(ParseYaml("fps: fast\n", "t"), "", &o), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("fps: -1\n", "t"), "", &o), ConfigError);
  EXPECT_THROW(ReadOptions(ParseYaml("- 1\n- 2\n", "t"), "", &o), ConfigError);
  EXPECT_THROW(ParseYaml("fps: [1, 2\n", "t"), ConfigError);
  EXPECT_THROW(LoadYamlFile("/nonexistent/file.yaml"), ConfigError);
}

TEST(Options, PrintsBackWhatItReads) {
  Opts o;
  o.fps = 12.5;
  const std::string text = OptionsToYaml(o);
  Opts back;
  ReadOptions(ParseYaml(text, "t"), "", &back);
  EXPECT_DOUBLE_EQ(back.fps, 12.5);
  EXPECT_EQ(back.inner.levels, 8);
}

}  // namespace
}  // namespace evp

namespace evp {
namespace {

TEST(Options, CommandLineOverridesLayOverTheFile) {
  const std::string path = ::testing::TempDir() + "evp_overrides_" + std::to_string(getpid()) + ".yaml";
  {
    std::ofstream f(path);
    f << "fps: 10\nname: file\ninner: {levels: 3}\n";
  }
  YAML::Node over(YAML::NodeType::Map);
  over["name"] = "flag";
  over["inner"]["levels"] = "5";
  Opts o;
  ReadConfigWithOverrides(path, over, &o);
  EXPECT_DOUBLE_EQ(o.fps, 10.0);   // from the file
  EXPECT_EQ(o.name, "flag");       // the flag wins
  EXPECT_EQ(o.inner.levels, 5);    // nested key by key
  YAML::Node unknown(YAML::NodeType::Map);
  unknown["nosuch"] = "1";
  EXPECT_THROW(ReadConfigWithOverrides(path, unknown, &o), ConfigError);  // still strict
  {
    std::ofstream f(path);
    f << "- 1\n- 2\n";
  }
  EXPECT_THROW(ReadConfigWithOverrides(path, over, &o), ConfigError);  // not a map
  std::remove(path.c_str());
  Opts d;
  ReadConfigWithOverrides("", YAML::Node(YAML::NodeType::Map), &d);  // no file: defaults
  EXPECT_EQ(d.name, "cam");
}

}  // namespace
}  // namespace evp
