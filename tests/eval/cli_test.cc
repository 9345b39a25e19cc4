#include "evp/eval/cli.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "eval_test_util.h"

namespace evp::eval {
namespace {

struct CliRun {
  int code;
  std::string out, err;
};

CliRun Eval(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = RunEvalCommand(args, ReaderRegistry::WithBuiltins(), out, err);
  return {code, out.str(), err.str()};
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/evp_eval_" + name;
  std::ofstream(path) << text;
  return path;
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const Trajectory gt = testing::Helix(200, 30.0);
    gt_ = Write("gt.txt", "# ground truth\n" + FormatTum(gt));
    est_ = Write("est.txt",
                 FormatTum(testing::Transform(gt, 0.5, testing::SomeRotation(), {1, 2, 3})));
  }
  std::string gt_, est_;
};

TEST_F(EvalCli, AteSim3PrintsTheFiguresAndWritesJsonAndPlot) {
  const std::string json = ::testing::TempDir() + "/evp_eval_ate.json";
  const std::string png = ::testing::TempDir() + "/evp_eval_ate.png";
  const CliRun r =
      Eval({"ate", "--gt", gt_, "--est", est_, "--align", "sim3", "--json", json, "--plot", png});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("ATE RMSE: 0.000000 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("scale 2.000000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("pairs: 200"), std::string::npos) << r.out;
  std::ifstream f(json);
  std::stringstream ss;
  ss << f.rdbuf();
  for (const char* key : {"\"rmse_m\"", "\"mean_m\"", "\"median_m\"", "\"max_m\"", "\"scale\": 2",
                          "\"pairs\": 200", "\"align\": \"sim3\""}) {
    EXPECT_NE(ss.str().find(key), std::string::npos) << key << " in " << ss.str();
  }
  const cv::Mat img = cv::imread(png);
  EXPECT_EQ(img.cols, 1700);
  EXPECT_EQ(img.rows, 1100);
}

TEST_F(EvalCli, RpePrintsPercentAndDegPerMetre) {
  const CliRun r = Eval(
      {"rpe", "--gt", gt_, "--est", est_, "--delta", "1", "--delta-unit", "m", "--align", "sim3"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("RPE translation: 0.0000 %"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RPE rotation: 0.000000 deg/m"), std::string::npos) << r.out;
}

TEST_F(EvalCli, MalformedFileIsExitOneWithTheLine) {
  const std::string bad = Write("bad.txt", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  const CliRun r = Eval({"ate", "--gt", gt_, "--est", bad});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find(bad + ":3: expected 8 numbers"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("ATE RMSE"), std::string::npos);
}

TEST_F(EvalCli, DegenerateInputsAreExitOne) {
  // No time overlap.
  Trajectory late = testing::Helix(50, 30.0, 1000.0);
  CliRun r = Eval({"ate", "--gt", gt_, "--est", Write("late.txt", FormatTum(late))});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("no time overlap"), std::string::npos) << r.err;
  // Two pairs.
  Trajectory two = testing::Helix(2, 30.0);
  r = Eval({"ate", "--gt", gt_, "--est", Write("two.txt", FormatTum(two))});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("need at least 3"), std::string::npos) << r.err;
  // All poses identical.
  Trajectory still = testing::Helix(50, 30.0);
  for (auto& p : still.poses) p.world_from_camera.translation().setConstant(1.0);
  r = Eval({"ate", "--gt", gt_, "--est", Write("still.txt", FormatTum(still))});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("identical"), std::string::npos) << r.err;
}

TEST_F(EvalCli, BadCommandLinesAreExitTwo) {
  EXPECT_EQ(Eval({}).code, kExitUsage);
  EXPECT_EQ(Eval({"atee", "--gt", gt_, "--est", est_}).code, kExitUsage);
  EXPECT_EQ(Eval({"ate", "--gt", gt_}).code, kExitUsage);
  EXPECT_EQ(Eval({"ate", "--gt", gt_, "--est", est_, "--align", "affine"}).code, kExitUsage);
  EXPECT_EQ(Eval({"ate", "--gt", gt_, "--est", est_, "--max-dt", "abc"}).code, kExitUsage);
  EXPECT_EQ(Eval({"ate", "--gt", gt_, "--est", est_, "--delta", "3"}).code, kExitUsage);
  EXPECT_EQ(Eval({"rpe", "--gt", gt_, "--est", est_, "--delta-unit", "km"}).code, kExitUsage);
  EXPECT_EQ(Eval({"ate", "--gt", gt_, "--est", est_, "--gt-format", "bag"}).code, kExitBadInput);
  EXPECT_EQ(Eval({"--help"}).code, kExitOk);
}

TEST_F(EvalCli, TheProgramReturnsTheExitCodes) {
  const char* bin = std::getenv("EVP_BIN_DIR");
  if (!bin) GTEST_SKIP() << "EVP_BIN_DIR not set";
  const std::string exe = std::string(bin) + "/evp-eval";
  if (!std::filesystem::exists(exe)) GTEST_SKIP() << "no " << exe;
  const std::string quiet = " > /dev/null 2>&1";
  EXPECT_EQ(
      std::system((exe + " ate --gt " + gt_ + " --est " + est_ + " --align sim3" + quiet).c_str()),
      0);
  const int bad = std::system((exe + " ate --gt " + gt_ + " --est /nonexistent" + quiet).c_str());
  EXPECT_TRUE(WIFEXITED(bad) && WEXITSTATUS(bad) == 1);
  const int usage = std::system((exe + " ate --gt " + gt_ + quiet).c_str());
  EXPECT_TRUE(WIFEXITED(usage) && WEXITSTATUS(usage) == 2);
}

}  // namespace
}  // namespace evp::eval
