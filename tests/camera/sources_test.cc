#include "evp/camera/sources.h"

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>

#include <fstream>

#include "test_images.h"

namespace evp::camera {
namespace {

using test::TempDir;

struct Pulled {
  std::vector<SourceFrame> frames;
  std::vector<std::string> skips;
  SourceStatus last = SourceStatus::kOk;
};

Pulled PullAll(ImageSource* s, int max_items = 10000) {
  Pulled p;
  SourceFrame f;
  std::string why;
  for (int i = 0; i < max_items; ++i) {
    p.last = s->Next(&f, &why);
    if (p.last == SourceStatus::kOk) {
      p.frames.push_back(f);
      f = SourceFrame{};
    } else if (p.last == SourceStatus::kSkip) {
      p.skips.push_back(why);
    } else {
      break;
    }
  }
  return p;
}

std::unique_ptr<ImageSource> Open(const std::string& path, const std::string& type = "auto",
                                  bool loop = false) {
  SourceOptions o;
  o.path = path;
  o.type = type;
  o.loop = loop;
  return OpenImageSource(o);
}

TEST(Sources, PlainFolderInNaturalOrderWithSynthesizedTimes) {
  TempDir dir;
  for (int i : {10, 2, 1}) cv::imwrite(dir / ("img" + std::to_string(i) + ".png"), test::MakeImage(64, 48, 1, i));
  test::WriteText(dir / "notes.txt", "not an image");
  EXPECT_EQ(DetectFolderLayout(dir.path()), "folder");
  auto s = Open(dir.path());
  EXPECT_EQ(s->Size(), 3);
  const Pulled p = PullAll(s.get());
  EXPECT_EQ(p.last, SourceStatus::kEnd);
  ASSERT_EQ(p.frames.size(), 3u);
  EXPECT_NE(p.frames[0].name.find("img1.png"), std::string::npos);
  EXPECT_NE(p.frames[1].name.find("img2.png"), std::string::npos);
  EXPECT_NE(p.frames[2].name.find("img10.png"), std::string::npos);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(p.frames[i].index, i);
    EXPECT_EQ(p.frames[i].utime, static_cast<int64_t>(std::llround(i * 1e6 / 30.0)));
    EXPECT_EQ(p.frames[i].image.channels(), 1);
    EXPECT_EQ(p.frames[i].image.cols, 64);
  }
}

TEST(Sources, KittiLayoutUsesTimesTxt) {
  TempDir dir;
  test::MakeKitti(dir.path(), 12);
  EXPECT_EQ(DetectFolderLayout(dir.path()), "kitti");
  auto s = Open(dir.path());
  EXPECT_NE(s->Describe().find("kitti"), std::string::npos);
  EXPECT_NEAR(s->NominalFps(), 10.0, 1e-6);
  const Pulled p = PullAll(s.get());
  ASSERT_EQ(p.frames.size(), 12u);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(p.frames[i].utime, i * 100000) << i;
  EXPECT_EQ(p.frames[3].image.rows, 96);
}

TEST(Sources, TumLayoutUsesRgbTxt) {
  TempDir dir;
  const double t0 = 1305031102.175304;
  test::MakeTum(dir.path(), 9, t0);
  EXPECT_EQ(DetectFolderLayout(dir.path()), "tum");
  const Pulled p = PullAll(Open(dir.path()).get());
  ASSERT_EQ(p.frames.size(), 9u);
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(static_cast<double>(p.frames[i].utime), (t0 + i / 30.0) * 1e6, 2.0) << i;
    EXPECT_EQ(p.frames[i].image.channels(), 3);
  }
}

TEST(Sources, EurocLayoutUsesDataCsv) {
  TempDir dir;
  const int64_t t0 = 1403636579763555584LL;
  test::MakeEuroc(dir.path(), 7, t0);
  EXPECT_EQ(DetectFolderLayout(dir.path()), "euroc");
  // The mav0 folder and the cam0 folder work as well as the sequence folder.
  for (const std::string& path : {dir.path(), dir / "mav0", dir / "mav0/cam0"}) {
    const Pulled p = PullAll(Open(path).get());
    ASSERT_EQ(p.frames.size(), 7u) << path;
    for (int i = 0; i < 7; ++i) EXPECT_EQ(p.frames[i].utime, t0 / 1000 + i * 50000) << i;
  }
}

TEST(Sources, CorruptAndMissingFilesAreSkippedWithAReason) {
  TempDir dir;
  test::MakeTum(dir.path(), 6);
  // Corrupt one listed image, truncate another to zero bytes, list a file that does not exist.
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir / "rgb")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  test::WriteText(files[1], "this is not a PNG file at all");
  std::ofstream(files[4], std::ios::trunc).close();
  std::ofstream(dir / "rgb.txt", std::ios::app) << "1305031200.000000 rgb/missing.png\n";
  const Pulled p = PullAll(Open(dir.path()).get());
  EXPECT_EQ(p.last, SourceStatus::kEnd);
  EXPECT_EQ(p.frames.size(), 4u);
  ASSERT_EQ(p.skips.size(), 3u);
  EXPECT_NE(p.skips[0].find("cannot decode"), std::string::npos) << p.skips[0];
  EXPECT_NE(p.skips[0].find(std::filesystem::path(files[1]).filename().string()), std::string::npos);
  EXPECT_NE(p.skips[1].find("cannot decode"), std::string::npos) << p.skips[1];
  EXPECT_NE(p.skips[2].find("cannot read"), std::string::npos) << p.skips[2];
  EXPECT_NE(p.skips[2].find("missing.png"), std::string::npos);
}

TEST(Sources, LoopKeepsTimeGoingForward) {
  TempDir dir;
  test::MakeKitti(dir.path(), 4);
  auto s = Open(dir.path(), "auto", /*loop=*/true);
  const Pulled p = PullAll(s.get(), 10);
  ASSERT_EQ(p.frames.size(), 10u);
  for (std::size_t i = 1; i < p.frames.size(); ++i) {
    EXPECT_EQ(p.frames[i].utime - p.frames[i - 1].utime, 100000) << i;
  }
  EXPECT_EQ(p.frames[4].index, 0);
}

TEST(Sources, OpenErrorsAreSourceErrorsNamingThePath) {
  TempDir dir;
  auto expect_error = [](const std::string& path, const std::string& type, const std::string& part) {
    try {
      Open(path, type);
      ADD_FAILURE() << "no SourceError for " << path;
    } catch (const SourceError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect_error(dir / "does-not-exist", "auto", "does-not-exist");
  expect_error(dir / "does-not-exist", "folder", "no such folder");
  std::filesystem::create_directories(dir / "empty");
  expect_error(dir / "empty", "auto", "has no images");
  // KITTI with fewer times than images.
  test::MakeKitti(dir / "kitti", 5);
  test::WriteText(dir / "kitti/times.txt", "0.0\n0.1\n");
  expect_error(dir / "kitti", "auto", "lists 2 times for 5 images");
  // TUM index with a malformed line: file and line number.
  test::MakeTum(dir / "tum", 2);
  std::ofstream(dir / "tum/rgb.txt", std::ios::app) << "garbage\n";
  expect_error(dir / "tum", "auto", "rgb.txt:6");
  expect_error(dir / "tum", "euroc", "EuRoC");
  expect_error("/dev/video97", "auto", "no such V4L2 device: /dev/video97");
  expect_error("97", "v4l2", "/dev/video97");
  expect_error(dir / "missing.mp4", "video", "no such video file");
  test::WriteText(dir / "fake.mp4", "not a video");
  expect_error(dir / "fake.mp4", "auto", "cannot open video file");
  expect_error(dir.path(), "url", "not a stream URL");
}

TEST(Sources, BadOptionsAreConfigErrors) {
  SourceOptions o;
  EXPECT_THROW(OpenImageSource(o), ConfigError);  // empty path
  o.path = "/tmp";
  o.type = "camera";
  EXPECT_THROW(OpenImageSource(o), ConfigError);
  o.type = "folder";
  o.folder_fps = 0;
  EXPECT_THROW(OpenImageSource(o), ConfigError);
}

TEST(Sources, VideoFileFramesAndTimes) {
  TempDir dir;
  const std::string path = dir / "clip.avi";
  {
    cv::VideoWriter w(path, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                      cv::Size(160, 120), true);
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 15; ++i) w.write(test::MakeImage(160, 120, 3, i));
  }
  auto s = Open(path);
  EXPECT_NE(s->Describe().find("video file"), std::string::npos);
  const Pulled p = PullAll(s.get());
  EXPECT_EQ(p.last, SourceStatus::kEnd);
  ASSERT_EQ(p.frames.size(), 15u);
  EXPECT_EQ(p.frames[0].image.cols, 160);
  EXPECT_EQ(p.frames[3].utime, 3 * 40000);
  // Looping reopens the file and keeps the time going.
  auto looped = Open(path, "video", true);
  const Pulled q = PullAll(looped.get(), 20);
  ASSERT_EQ(q.frames.size(), 20u);
  EXPECT_EQ(q.frames[16].utime - q.frames[15].utime, 40000);
  EXPECT_EQ(q.frames[16].index, 1);
}

TEST(Sources, ListDatasetForOfflineTools) {
  TempDir dir;
  test::MakeEuroc(dir.path(), 3);
  const std::vector<DatasetEntry> entries = ListDataset(dir.path());
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_TRUE(std::filesystem::exists(entries[2].path));
  EXPECT_GT(entries[1].utime, entries[0].utime);
}

}  // namespace
}  // namespace evp::camera

namespace evp::camera {
namespace {

#ifdef EVP_CAMERA_HAS_SIM
TEST(Sources, SimRendersTheScenarioFlight) {
  test::TempDir dir;
  test::WriteText(dir / "s.yaml",
                  "name: tiny\n"
                  "ground: {image_path: \"\", procedural: {size_px: 512, seed: 3}}\n"
                  "render: {camera: {width: 160, height: 96, fx: 105, fy: 105, cx: 79.5, cy: 47.5}}\n"
                  "trajectory: {type: circle, altitude_m: 5, speed_m_s: 2, circle: {radius_m: 5, laps: 1}}\n"
                  "capture: {fps: 10, duration_s: 0.5, exposure_s: 0}\n");
  SourceOptions o;
  o.type = "sim";
  o.path = dir / "s.yaml";
  auto s = OpenImageSource(o);
  EXPECT_EQ(s->Size(), 6);
  EXPECT_NEAR(s->NominalFps(), 10.0, 1e-9);
  const Pulled p = PullAll(s.get());
  EXPECT_EQ(p.last, SourceStatus::kEnd);
  ASSERT_EQ(p.frames.size(), 6u);
  for (std::size_t i = 0; i < p.frames.size(); ++i) {
    EXPECT_EQ(p.frames[i].image.cols, 160);
    EXPECT_EQ(p.frames[i].image.rows, 96);
    EXPECT_EQ(p.frames[i].utime, static_cast<int64_t>(i) * 100000);
    cv::Scalar mean, stddev;
    cv::meanStdDev(p.frames[i].image, mean, stddev);
    EXPECT_GT(stddev[0], 5.0) << "textured ground expected";
  }
  EXPECT_GT(cv::norm(p.frames[0].image, p.frames[5].image, cv::NORM_L1), 0.0);  // the camera moves
  o.path = dir / "missing.yaml";
  EXPECT_THROW(OpenImageSource(o), SourceError);
}
#endif

}  // namespace
}  // namespace evp::camera
