// evp-record with the real lcm-logger over UDP multicast, in a private network namespace.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <filesystem>
#include <regex>
#include <thread>

#include "../camera/process.h"
#include "../camera/test_images.h"
#include "evp/record/log_reader.h"
#include "evp/record/recorder.h"
#include "log_fixture.h"
#include "support/netns.h"

namespace evp::record {
namespace {

using namespace std::chrono_literals;
const char* kUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";

std::vector<std::string> LogsIn(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::map<std::string, std::vector<int64_t>> SeqsByChannel(const std::vector<std::string>& files) {
  std::map<std::string, std::vector<int64_t>> out;
  for (const auto& f : files) {
    LogReader r(f);
    LogEvent e;
    while (r.Next(&e)) {
      evp::image_t m;
      if (m.decode(e.data.data(), 0, static_cast<int>(e.data.size())) == static_cast<int>(e.data.size())) {
        out[e.channel].push_back(m.header.seq);
      } else {
        out[e.channel].push_back(-1);
      }
    }
    EXPECT_TRUE(r.damage().empty()) << f;
  }
  return out;
}

// Waits until a log file exists in `dir`, then a little more for the subscription.
bool WaitForLogFile(const std::string& dir) {
  for (int i = 0; i < 500; ++i) {
    if (std::filesystem::exists(dir) && !LogsIn(dir).empty()) {
      std::this_thread::sleep_for(300ms);
      return true;
    }
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST(RecordNetns, SigintLeavesEveryReceivedMessageOnDisk) {
  EVP_REQUIRE_NETNS();
  test::TempDir dir;
  const std::string logs = dir / "logs";
  test::Child rec({test::BinDir() + "/evp-record", "--dir", logs, "--lcm-url", kUrl}, dir.path());
  ASSERT_TRUE(WaitForLogFile(logs)) << test::ReadFile(dir / "out-0.err");
  const std::vector<std::string> files = LogsIn(logs);
  ASSERT_EQ(files.size(), 1u);
  EXPECT_TRUE(std::regex_match(std::filesystem::path(files[0]).filename().string(),
                               std::regex(R"(evp-\d{4}-\d\d-\d\d-\d{6}\.lcm\.00)")))
      << files[0];
  lcm::LCM lcm(kUrl);
  ASSERT_TRUE(lcm.good());
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const evp::image_t m = test::MakeImageMsg(i, 1000 + i, 40000);  // ~40 KB, several fragments
    lcm.publish("IMAGE", &m);
    // ~20 MB/s: what a loaded 2-core machine's logger reads without UDP loss.
    std::this_thread::sleep_for(2ms);
  }
  // SIGINT shortly after the last message (time for it to leave the socket, not for the
  // logger to write it): evp-record forwards it and waits for lcm-logger to write and close.
  std::this_thread::sleep_for(100ms);
  rec.Signal(SIGINT);
  const test::ProcessResult r = rec.Wait(20);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(r.stop_seconds, 7.0);
  const auto seqs = SeqsByChannel(LogsIn(logs));
  ASSERT_TRUE(seqs.count("IMAGE")) << r.out << r.err;
  const std::vector<int64_t>& got = seqs.at("IMAGE");
  std::string missing;
  for (int i = 0, j = 0; i < n; ++i) {
    if (j < static_cast<int>(got.size()) && got[j] == i) {
      ++j;
    } else {
      missing += " " + std::to_string(i);
    }
  }
  EXPECT_EQ(static_cast<int>(got.size()), n) << "missing seqs:" << missing;
  EXPECT_NE(r.out.find("1 file(s)"), std::string::npos) << r.out;
}

TEST(RecordNetns, RotatesBySizeAndFiltersChannels) {
  EVP_REQUIRE_NETNS();
  test::TempDir dir;
  const std::string logs = dir / "logs";
  test::Child rec({test::BinDir() + "/evp-record", "--dir", logs, "--lcm-url", kUrl, "--split-mb",
                   "1", "--channels", "IMAGE.*", "--prefix", "flight"},
                  dir.path());
  ASSERT_TRUE(WaitForLogFile(logs));
  lcm::LCM lcm(kUrl);
  const int n = 100;
  for (int i = 0; i < n; ++i) {
    const evp::image_t m = test::MakeImageMsg(i, 1000 + i, 50000);
    lcm.publish("IMAGE/d2", &m);
    const evp::pose_t p = test::MakePoseMsg(i, 1000 + i);
    lcm.publish("POSE", &p);
    std::this_thread::sleep_for(2ms);
  }
  rec.Signal(SIGINT);
  const test::ProcessResult r = rec.Wait(20);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> files = LogsIn(logs);
  EXPECT_GE(files.size(), 4u);  // 5 MB in 1 MB files
  for (std::size_t i = 0; i < files.size(); ++i) {
    char suffix[8];
    std::snprintf(suffix, sizeof suffix, ".%02zu", i);
    EXPECT_EQ(files[i].substr(files[i].size() - 3), suffix) << files[i];
    EXPECT_NE(files[i].find("/flight-"), std::string::npos);
  }
  const auto seqs = SeqsByChannel(files);
  EXPECT_EQ(seqs.count("POSE"), 0u);
  ASSERT_TRUE(seqs.count("IMAGE/d2"));
  EXPECT_EQ(static_cast<int>(seqs.at("IMAGE/d2").size()), n);
}

TEST(RecordNetns, CameraRecordLog2DbImageRowsEqualImagesPublished) {
  EVP_REQUIRE_NETNS();
  test::TempDir dir;
  test::MakeKitti(dir / "seq", 25, 640, 380);
  const std::string logs = dir / "logs";
  test::Child rec({test::BinDir() + "/evp-record", "--dir", logs, "--lcm-url", kUrl}, dir.path());
  ASSERT_TRUE(WaitForLogFile(logs));
  const test::ProcessResult cam = test::RunProcess(
      {test::BinDir() + "/evp-camera", "--source", dir / "seq", "--loop", "--max-images", "120",
       "--fps", "60", "--colour", "bgr", "--lcm-url", kUrl},
      dir.path());
  ASSERT_EQ(cam.exit_code, 0) << cam.err;
  const auto pos = cam.out.find("images_published: ");
  ASSERT_NE(pos, std::string::npos) << cam.out;
  const int published = std::stoi(cam.out.substr(pos + 18));
  EXPECT_EQ(published, 120);
  rec.Signal(SIGINT);
  const test::ProcessResult r = rec.Wait(20);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> files = LogsIn(logs);
  ASSERT_EQ(files.size(), 1u);
  const test::ProcessResult db = test::RunProcess(
      {test::BinDir() + "/evp-log2db", files[0], dir / "flight.sqlite"}, dir.path());
  EXPECT_EQ(db.exit_code, 0) << db.err;
  EXPECT_NE(db.out.find("table image: " + std::to_string(published) + " rows"), std::string::npos)
      << db.out;
  EXPECT_NE(db.out.find("table node_status: "), std::string::npos) << db.out;
}

TEST(RecordNetns, LoggerCommandAvoidsTheLcmLogger131FlagBugs) {
  RecordOptions o;
  o.transport.lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  const std::vector<std::string> cmd = LoggerCommand(o);
  EXPECT_EQ(cmd[0], "lcm-logger");
  EXPECT_EQ(cmd[1], "--lcm-url=udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304");
  for (const auto& a : cmd) {
    EXPECT_NE(a, "-l");
    EXPECT_NE(a, "--increment");
    EXPECT_NE(a, "--strftime");
  }
  o.logger = "/nonexistent/lcm-logger";
  o.dir = test::TempDir().path() + "-x";
  EXPECT_THROW(Recorder{o}, RecordError);
  std::filesystem::remove_all(o.dir);
}

}  // namespace
}  // namespace evp::record
