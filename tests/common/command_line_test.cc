#include "evp/common/command_line.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <vector>

namespace evp {
namespace {

struct Transport {
  std::string lcm_url = "";
  int recv_buf_bytes = 1024;
  template <class V>
  void Fields(V& v) {
    v("lcm_url", lcm_url, "");
    v("recv_buf_bytes", recv_buf_bytes, "bytes");
  }
};

struct Deep {
  Transport transport;
  template <class V>
  void Fields(V& v) { v("transport", transport, ""); }
};

struct Opts {
  double fps = 30.0;
  bool enabled = true;
  std::string host = "localhost";
  int port = 0;
  Transport transport;
  Deep deep;
  template <class V>
  void Fields(V& v) {
    v("fps", fps, "Hz");
    v("enabled", enabled, "");
    v("host", host, "");
    v("port", port, "");
    v("transport", transport, "");
    v("deep", deep, "");
  }
  void Check() const { EVP_CONFIG_CHECK(fps > 0, "fps must be > 0"); }
};

CommandLine MakeCli() {
  CommandLine cli("evp-test", "usage: evp-test\n");
  cli.Value("--fps", "fps");
  cli.Value("--lcm-url", "transport.lcm_url");
  cli.Value("--deep-url", "deep.transport.lcm_url");
  cli.Switch("--disabled", "enabled", false);
  cli.Custom("--remote", [](const std::string& v, YAML::Node* o) {
    const auto colon = v.rfind(':');
    if (colon == std::string::npos) throw ConfigError("--remote needs HOST:PORT");
    (*o)["host"] = v.substr(0, colon);
    (*o)["port"] = v.substr(colon + 1);
  });
  return cli;
}

CommandLine::Outcome Parse(CommandLine& cli, std::vector<const char*> args) {
  args.insert(args.begin(), "evp-test");
  return cli.Parse(static_cast<int>(args.size()), args.data());
}

TEST(CommandLine, FlagsOverrideTheFileAtAnyDepth) {
  char path[] = "/tmp/evp_cli_testXXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  close(fd);
  {
    std::ofstream f(path);
    f << "fps: 10\ntransport: {lcm_url: 'memq://', recv_buf_bytes: 2048}\n";
  }
  CommandLine cli = MakeCli();
  ASSERT_EQ(Parse(cli, {"--config", path, "--lcm-url", "udpm://239.255.76.67:7667", "--disabled",
                        "--deep-url", "memq://x", "--remote", "base:14580", "--log-level", "debug",
                        "--print-config"}),
            CommandLine::kRun);
  Opts o;
  cli.Load(&o);
  std::remove(path);
  EXPECT_DOUBLE_EQ(o.fps, 10.0);                             // from the file
  EXPECT_EQ(o.transport.lcm_url, "udpm://239.255.76.67:7667");  // the flag wins
  EXPECT_EQ(o.transport.recv_buf_bytes, 2048);               // the file's sibling key stays
  EXPECT_EQ(o.deep.transport.lcm_url, "memq://x");
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.host, "base");
  EXPECT_EQ(o.port, 14580);
  EXPECT_EQ(cli.log_level(), "debug");
  EXPECT_TRUE(cli.print_config());
  EXPECT_EQ(cli.config_file(), path);
}

TEST(CommandLine, ErrorsNameTheConfigFile) {
  char path[] = "/tmp/evp_cli_testXXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  close(fd);
  {
    std::ofstream f(path);
    f << "fps: 10\nnosuch: 1\n";
  }
  CommandLine cli = MakeCli();
  ASSERT_EQ(Parse(cli, {"--config", path}), CommandLine::kRun);
  Opts o;
  try {
    cli.Load(&o);
    ADD_FAILURE() << "unknown key accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find(path), 0u) << what;
    EXPECT_NE(what.find("nosuch"), std::string::npos) << what;
  }
  std::remove(path);
}

TEST(CommandLine, HelpStopsParsing) {
  CommandLine cli = MakeCli();
  testing::internal::CaptureStdout();
  EXPECT_EQ(Parse(cli, {"--help", "--nosuch"}), CommandLine::kHelp);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "usage: evp-test\n");
}

TEST(CommandLine, BadCommandLinesAreConfigErrors) {
  {
    CommandLine cli = MakeCli();
    EXPECT_THROW(Parse(cli, {"--nosuch"}), ConfigError);
  }
  {
    CommandLine cli = MakeCli();
    EXPECT_THROW(Parse(cli, {"--fps"}), ConfigError);  // missing value
  }
  {
    CommandLine cli = MakeCli();
    EXPECT_THROW(Parse(cli, {"--remote", "nocolon"}), ConfigError);
  }
  {
    CommandLine cli = MakeCli();
    ASSERT_EQ(Parse(cli, {"--fps", "-3"}), CommandLine::kRun);
    Opts o;
    EXPECT_THROW(cli.Load(&o), ConfigError);  // Check() runs
  }
  {
    CommandLine cli = MakeCli();
    ASSERT_EQ(Parse(cli, {"--fps", "fast"}), CommandLine::kRun);
    Opts o;
    EXPECT_THROW(cli.Load(&o), ConfigError);  // not a number
  }
  {
    CommandLine cli = MakeCli();
    ASSERT_EQ(Parse(cli, {"--config", "/nonexistent/evp.yaml"}), CommandLine::kRun);
    Opts o;
    EXPECT_THROW(cli.Load(&o), ConfigError);
  }
  CommandLine cli = MakeCli();
  EXPECT_THROW(cli.Value("--fps", "fps"), ConfigError);  // declared twice
}

TEST(CommandLine, SetPathRefusesToDescendIntoAScalar) {
  YAML::Node root(YAML::NodeType::Map);
  root["fps"] = 3;
  EXPECT_THROW(CommandLine::SetPath(&root, "fps.x", YAML::Node(1)), ConfigError);
  CommandLine::SetPath(&root, "a.b.c", YAML::Node(7));
  EXPECT_EQ(root["a"]["b"]["c"].as<int>(), 7);
  EXPECT_EQ(root["fps"].as<int>(), 3);
}

}  // namespace
}  // namespace evp

namespace evp {
namespace {

int SetupCode(std::vector<const char*> args, Opts* o) {
  CommandLine cli = MakeCli();
  args.insert(args.begin(), "evp-test");
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const std::optional<int> code = cli.Setup(static_cast<int>(args.size()), args.data(), o);
  testing::internal::GetCapturedStdout();
  testing::internal::GetCapturedStderr();
  return code ? *code : -1;
}

TEST(CommandLine, SetupTellsMainWhetherToGoOn) {
  Opts o;
  EXPECT_EQ(SetupCode({"--fps", "12"}, &o), -1);  // go on
  EXPECT_DOUBLE_EQ(o.fps, 12.0);
  EXPECT_EQ(SetupCode({"--help"}, &o), 0);
  EXPECT_EQ(SetupCode({"--print-config"}, &o), 0);
  EXPECT_EQ(SetupCode({"--nosuch"}, &o), 2);
  EXPECT_EQ(SetupCode({"--fps", "0"}, &o), 2);  // Check() fails
}

}  // namespace
}  // namespace evp
