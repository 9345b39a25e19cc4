// evp-camera as a user runs it: exit codes, messages, effective config, SIGINT.
#include <gtest/gtest.h>

#include "process.h"
#include "test_images.h"

namespace evp::test {
namespace {

std::string Camera() { return BinDir() + "/evp-camera"; }

TEST(CameraApp, PublishesAFolderAndPrintsTheCount) {
  TempDir dir;
  MakeKitti(dir / "seq", 12);
  const ProcessResult r =
      RunProcess({Camera(), "--source", dir / "seq", "--fps", "0", "--lcm-url", "memq://"}, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("# evp-camera effective config"), std::string::npos);
  EXPECT_NE(r.out.find("width: 640"), std::string::npos);
  EXPECT_NE(r.out.find("images_published: 12"), std::string::npos) << r.out;
}

TEST(CameraApp, SourceThatCannotOpenExitsThree) {
  TempDir dir;
  const ProcessResult r = RunProcess({Camera(), "--source", dir / "nothing-here", "--lcm-url", "memq://"}, dir.path());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("cannot open the source"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nothing-here"), std::string::npos) << r.err;
  const ProcessResult d = RunProcess({Camera(), "--source", "/dev/video93", "--lcm-url", "memq://"}, dir.path());
  EXPECT_EQ(d.exit_code, 3);
  EXPECT_NE(d.err.find("no such V4L2 device"), std::string::npos) << d.err;
}

TEST(CameraApp, BadOptionsExitTwo) {
  TempDir dir;
  MakeKitti(dir / "seq", 2);
  EXPECT_EQ(RunProcess({Camera(), "--frobnicate"}, dir.path()).exit_code, 2);
  EXPECT_EQ(RunProcess({Camera(), "--source", dir / "seq", "--fps", "fast"}, dir.path()).exit_code, 2);
  EXPECT_EQ(RunProcess({Camera(), "--source", dir / "seq", "--jpeg-quality", "0"}, dir.path()).exit_code, 2);
  EXPECT_EQ(RunProcess({Camera()}, dir.path()).exit_code, 2);  // no source
  WriteText(dir / "cam.yaml", "source:\n  path: " + (dir / "seq") + "\n  lop: true\n");
  const ProcessResult r = RunProcess({Camera(), "--config", dir / "cam.yaml"}, dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown key 'source.lop'"), std::string::npos) << r.err;
  EXPECT_EQ(RunProcess({Camera(), "--config", dir / "missing.yaml"}, dir.path()).exit_code, 2);
}

TEST(CameraApp, ConfigFileWithFlagOverrides) {
  TempDir dir;
  MakeKitti(dir / "seq", 4);
  WriteText(dir / "cam.yaml",
            "source:\n  path: " + (dir / "seq") + "\nimage:\n  width: 320\n  height: 190\nfps: 0\n"
            "transport:\n  lcm_url: memq://\n");
  const ProcessResult r =
      RunProcess({Camera(), "--config", dir / "cam.yaml", "--colour", "bgr", "--print-config"}, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("width: 320"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("colour: bgr"), std::string::npos) << r.out;
  const ProcessResult run = RunProcess({Camera(), "--config", dir / "cam.yaml", "--max-images", "3", "--loop"}, dir.path());
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("images_published: 3"), std::string::npos) << run.out;
}

TEST(CameraApp, ShippedConfigFileLoads) {
  TempDir dir;
  MakeKitti(dir / "seq", 2);
  const char* src = std::getenv("EVP_SOURCE_DIR");
  ASSERT_NE(src, nullptr);
  const ProcessResult r = RunProcess({Camera(), "--config", std::string(src) + "/config/camera/default.yaml",
                                      "--source", dir / "seq", "--print-config"},
                                     dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("jpeg_quality: 90"), std::string::npos) << r.out;
}

TEST(CameraApp, StopsCleanlyOnSigint) {
  TempDir dir;
  MakeKitti(dir / "seq", 5);
  Child c({Camera(), "--source", dir / "seq", "--loop", "--fps", "30", "--lcm-url", "memq://"}, dir.path());
  ASSERT_TRUE(c.WaitForOutput("publishing"));  // start-up (loading OpenCV) can take a while
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  c.Signal(SIGINT);
  const ProcessResult r = c.Wait(20);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(r.stop_seconds, 2.0);
  EXPECT_NE(r.out.find("images_published: "), std::string::npos) << r.out;
  const auto pos = r.out.find("images_published: ");
  EXPECT_GT(std::stoi(r.out.substr(pos + 18)), 0);
}

}  // namespace
}  // namespace evp::test
