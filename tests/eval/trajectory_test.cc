#include "evp/eval/trajectory.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

namespace evp::eval {
namespace {

void ExpectErrorContains(const std::function<void()>& fn, const std::string& text) {
  try {
    fn();
    FAIL() << "no EvalError; expected one containing '" << text << "'";
  } catch (const EvalError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(Tum, ParsesPosesCommentsAndCommas) {
  const Trajectory t = ParseTum(
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "1.0 1 2 3 0 0 0 1\n"
      "1.5,4,5,6,0,0,0.7071067811865476,0.7071067811865476\r\n",
      "t.txt");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t.poses[0].t_s, 1.0);
  EXPECT_EQ(t.poses[0].world_from_camera.translation(), Eigen::Vector3d(1, 2, 3));
  // qz = qw = 1/sqrt(2): 90 deg about z, x axis -> y axis.
  const Eigen::Vector3d x = t.poses[1].world_from_camera.linear() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_EQ(t.poses[1].world_from_camera.translation(), Eigen::Vector3d(4, 5, 6));
}

TEST(Tum, MalformedLinesNameTheLine) {
  ExpectErrorContains([] { ParseTum("1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n", "a.txt"); },
                      "a.txt:2: expected 8 numbers");
  ExpectErrorContains([] { ParseTum("# c\n1 0 0 0 0 0 0 1\n2 0 0 x 0 0 0 1\n", "a.txt"); },
                      "a.txt:3: not a number: 'x'");
  ExpectErrorContains([] { ParseTum("1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "a.txt"); },
                      "a.txt:2: timestamp");
  ExpectErrorContains([] { ParseTum("1 0 0 0 0 0 0 0\n", "a.txt"); }, "a.txt:1: zero quaternion");
  ExpectErrorContains([] { ParseTum("1 0 0 0 0 0 0 2\n", "a.txt"); },
                      "a.txt:1: quaternion not unit");
  ExpectErrorContains([] { ParseTum("1 0 0 0 0 0 0 1.2\n", "a.txt"); },
                      "a.txt:1: quaternion not unit");
  ExpectErrorContains([] { ParseTum("1 nan 0 0 0 0 0 1\n", "a.txt"); }, "a.txt:1: not a number");
  ExpectErrorContains([] { ParseTum("# only a comment\n", "a.txt"); }, "a.txt: no poses");
}

TEST(Tum, SlightlyNonUnitQuaternionsAreNormalizedAndCounted) {
  const Trajectory t =
      ParseTum("1 0 0 0 0 0 0 1.0005\n2 0 0 0 0 0 0 1.05\n3 0 0 0 0 0 0.6 0.8\n", "q");
  EXPECT_EQ(t.renormalized, 1u);
  EXPECT_NEAR(t.worst_norm_error, 0.05, 1e-12);
  EXPECT_NEAR(Eigen::Quaterniond(t.poses[1].world_from_camera.linear()).norm(), 1.0, 1e-12);
}

TEST(Kitti, ParsesRowsWithTimes) {
  const Trajectory t = ParseKitti(
      "1 0 0 0.5 0 1 0 0.25 0 0 1 2\n"
      "0 -1 0 1 1 0 0 2 0 0 1 3\n",
      "0.0\n0.1\n", "p.txt");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t.poses[1].t_s, 0.1);
  EXPECT_EQ(t.poses[0].world_from_camera.translation(), Eigen::Vector3d(0.5, 0.25, 2));
  EXPECT_EQ(t.poses[1].world_from_camera.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_NEAR(t.poses[1].world_from_camera.linear()(0, 1), -1.0, 1e-12);
  EXPECT_NEAR(t.poses[1].world_from_camera.linear()(1, 0), 1.0, 1e-12);
  // Without times: the line index.
  EXPECT_DOUBLE_EQ(
      ParseKitti("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n", "", "p").poses[1].t_s, 1.0);
}

TEST(Kitti, BadInputIsAnError) {
  ExpectErrorContains([] { ParseKitti("1 0 0 0 0 1 0 0 0 0 1\n", "", "p.txt"); },
                      "p.txt:1: expected 12 numbers");
  ExpectErrorContains([] { ParseKitti("2 0 0 0 0 1 0 0 0 0 1 0\n", "", "p.txt"); },
                      "p.txt:1: the 3x3 part is not a rotation");
  ExpectErrorContains(
      [] { ParseKitti("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n", "0\n", "p.txt"); },
      "p.txt:2: more poses than timestamps");
  ExpectErrorContains([] { ParseKitti("1 0 0 0 0 1 0 0 0 0 1 0\n", "0\n1\n", "p.txt"); },
                      "1 poses but 2 timestamps");
}

TEST(Kitti, ReadsTheSharedSequence) {
  const char* shared = std::getenv("EVP_SHARED_DATA");
  const std::string dir = std::string(shared ? shared : "") + "/kitti07";
  if (!shared || !std::filesystem::exists(dir + "/poses.txt")) GTEST_SKIP() << "no " << dir;
  const ReaderRegistry readers = ReaderRegistry::WithBuiltins();
  TrajectoryInput in;
  in.path = dir + "/poses.txt";
  in.format = "kitti";
  in.times_path = dir + "/times.txt";
  const Trajectory t = readers.Read(in);
  ASSERT_EQ(t.size(), 160u);
  EXPECT_NEAR(t.poses[1].t_s, 0.1038752, 1e-9);
  EXPECT_NEAR(t.poses[2].world_from_camera.translation().z(), 0.1857373, 1e-9);
}

TEST(Euroc, ParsesNanosecondsAndWxyz) {
  const Trajectory t = ParseEuroc(
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
      "q_RS_z [], v_RS_R_x [m s^-1]\n"
      "1403636580838555648,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,"
      "-0.027876\n"
      "1403636580843555328,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863,"
      "-0.029272\n",
      "data.csv");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t.poses[0].t_s, 1403636580.838555648, 1e-6);
  EXPECT_NEAR(t.poses[1].t_s - t.poses[0].t_s, 0.00499968, 1e-6);
  const Eigen::Quaterniond q(t.poses[0].world_from_camera.linear());
  const double n = std::sqrt(0.534108 * 0.534108 + 0.153029 * 0.153029 + 0.827383 * 0.827383 +
                             0.082152 * 0.082152);
  EXPECT_NEAR(std::abs(q.w()), 0.534108 / n, 1e-9);
  EXPECT_NEAR(q.x() * (q.w() > 0 ? 1 : -1), -0.153029 / n, 1e-9);
  EXPECT_EQ(t.poses[0].world_from_camera.translation(),
            Eigen::Vector3d(4.688319, -1.786938, 0.783338));
  ExpectErrorContains([] { ParseEuroc("#h\n1,2,3\n", "d.csv"); }, "d.csv:2: expected at least 8");
}

TEST(Registry, UnknownFormatAndMissingFile) {
  const ReaderRegistry readers = ReaderRegistry::WithBuiltins();
  TrajectoryInput in;
  in.path = "x";
  in.format = "bag";
  ExpectErrorContains([&] { readers.Read(in); }, "unknown trajectory format 'bag'");
  in.format = "tum";
  in.path = "/nonexistent/traj.txt";
  ExpectErrorContains([&] { readers.Read(in); }, "/nonexistent/traj.txt: cannot open");
}

// A reader for another source plugs in by name (as the LCM log reader will).
class FixedReader : public TrajectoryReader {
 public:
  Trajectory Read(const TrajectoryInput& in) const override {
    Trajectory t;
    t.name = in.channel;
    t.poses.resize(1);
    return t;
  }
  std::string Describe() const override { return "fixed"; }
};

TEST(Registry, AddedReadersAreUsedByFormatName) {
  ReaderRegistry readers = ReaderRegistry::WithBuiltins();
  readers.Add("lcmlog", std::make_unique<FixedReader>());
  TrajectoryInput in;
  in.format = "lcmlog";
  in.channel = "POSE";
  EXPECT_EQ(readers.Read(in).name, "POSE");
}

}  // namespace
}  // namespace evp::eval
