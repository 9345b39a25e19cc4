// evp-eval on LCM logs: POSE against GROUND_TRUTH, damaged events skipped, clear errors.
#include "evp/eval_lcm/lcmlog_reader.h"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <sstream>

#include "evp/body_state_t.hpp"
#include "evp/eval/cli.h"
#include "evp/pose_t.hpp"

namespace evp::eval_lcm {
namespace {

template <class T>
void Write(lcm::LogFile* log, const std::string& channel, const T& msg, int64_t t) {
  std::vector<uint8_t> buf(msg.getEncodedSize());
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  lcm::LogEvent ev;
  ev.eventnum = 0;
  ev.timestamp = t;
  ev.channel = channel;
  ev.datalen = static_cast<int32_t>(buf.size());
  ev.data = buf.data();
  log->writeEvent(&ev);
}

class LcmLogReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = ::testing::TempDir() + "evp_eval_lcmlog_" + std::to_string(getpid()) + ".lcm";
    lcm::LogFile log(path_, "w");
    for (int i = 0; i < 50; ++i) {
      const int64_t t = 1'000'000 + i * 100'000;
      const double x = 0.5 * i, y = 0.1 * i * i * 0.05;
      evp::body_state_t gt{};
      gt.header.seq = i;
      gt.header.utime = t;
      gt.orientation_wxyz[0] = gt.camera_orientation_wxyz[0] = 1.0;
      gt.position_m[0] = gt.camera_position_m[0] = x + 100.0;  // world origin elsewhere
      gt.position_m[1] = gt.camera_position_m[1] = y;
      Write(&log, "GROUND_TRUTH", gt, t);
      evp::pose_t p{};
      p.header.seq = i;
      p.header.utime = t;
      p.orientation_wxyz[0] = 1.0;
      p.position_m[0] = x;
      p.position_m[1] = y;
      p.tracking_state = i < 5 ? evp::pose_t::STATE_INITIALIZING : evp::pose_t::STATE_OK;
      Write(&log, "POSE", p, t + 30'000);
    }
    // A damaged POSE event: the bytes of a pose cut short.
    evp::pose_t p{};
    p.orientation_wxyz[0] = 1.0;
    std::vector<uint8_t> buf(p.getEncodedSize());
    p.encode(buf.data(), 0, static_cast<int>(buf.size()));
    lcm::LogEvent ev;
    ev.timestamp = 9'000'000;
    ev.channel = "POSE";
    ev.datalen = static_cast<int32_t>(buf.size() / 2);
    ev.data = buf.data();
    log.writeEvent(&ev);
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::string path_;
};

TEST_F(LcmLogReaderTest, ReadsPoseAndGroundTruth) {
  auto reader = MakeLcmLogReader();
  eval::TrajectoryInput in;
  in.path = path_;
  in.format = "lcmlog";
  in.channel = "POSE";
  const eval::Trajectory est = reader->Read(in);
  EXPECT_EQ(est.size(), 45u);  // 5 initializing poses carry no position
  EXPECT_NE(est.name.find("1 undecodable"), std::string::npos) << est.name;
  in.channel = "GROUND_TRUTH";
  const eval::Trajectory gt = reader->Read(in);
  EXPECT_EQ(gt.size(), 50u);
  EXPECT_NEAR(gt.poses[0].world_from_camera.translation().x(), 100.0, 1e-12);
}

TEST_F(LcmLogReaderTest, AteOfAShiftedCopyIsZeroWithRigidAlignment) {
  eval::ReaderRegistry readers = eval::ReaderRegistry::WithBuiltins();
  readers.Add("lcmlog", MakeLcmLogReader());
  std::ostringstream out, err;
  const int rc = eval::RunEvalCommand({"ate", "--gt", path_, "--gt-format", "lcmlog",
                                       "--gt-channel", "GROUND_TRUTH", "--est", path_,
                                       "--est-format", "lcmlog", "--est-channel", "POSE",
                                       "--align", "se3", "--max-dt", "0.05"},
                                      readers, out, err);
  ASSERT_EQ(rc, 0) << err.str();
  EXPECT_NE(out.str().find("ATE RMSE: 0.000"), std::string::npos) << out.str();
}

TEST_F(LcmLogReaderTest, ClearErrors) {
  auto reader = MakeLcmLogReader();
  eval::TrajectoryInput in;
  in.path = path_;
  in.channel = "IMAGE";
  EXPECT_THROW(reader->Read(in), eval::EvalError);
  in.channel = "POSE/d7";  // no such vehicle in the log
  EXPECT_THROW(reader->Read(in), eval::EvalError);
  in.path = "/nonexistent.lcm";
  in.channel = "POSE";
  EXPECT_THROW(reader->Read(in), eval::EvalError);
}

}  // namespace
}  // namespace evp::eval_lcm
