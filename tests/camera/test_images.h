#pragma once
// Test helpers: generated image folders in a temporary directory, in every dataset layout.

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace evp::test {

/// A directory under $TMPDIR removed on scope exit.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "evp-test") {
    std::string tmpl = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return path_ + "/" + rel; }

 private:
  std::string path_;
};

/// A textured test image (random blocks and a frame number drawn in), `channels` 1 or 3.
inline cv::Mat MakeImage(int width, int height, int channels, int index, unsigned seed = 7) {
  std::mt19937 rng(seed + static_cast<unsigned>(index));
  cv::Mat img(height, width, CV_8UC(channels));
  cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(img, img, cv::Size(7, 7), 2.0);
  for (int k = 0; k < 20; ++k) {
    const cv::Point p(static_cast<int>(rng() % width), static_cast<int>(rng() % height));
    cv::rectangle(img, p, p + cv::Point(width / 10, height / 10), cv::Scalar::all(rng() % 256), -1);
  }
  cv::putText(img, std::to_string(index), cv::Point(10, height / 2), cv::FONT_HERSHEY_SIMPLEX,
              2.0, cv::Scalar::all(255), 3);
  return img;
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

/// Writes `n` images named by `name(i)` into `dir` (created).
template <class NameFn>
void WriteImages(const std::string& dir, int n, int width, int height, int channels, NameFn name,
                 const std::string& ext = ".png") {
  std::filesystem::create_directories(dir);
  for (int i = 0; i < n; ++i) {
    cv::imwrite(dir + "/" + name(i) + ext, MakeImage(width, height, channels, i));
  }
}

inline std::string Zero6(int i) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d", i);
  return b;
}

/// KITTI odometry sequence: image_0/000000.png..., times.txt (seconds, 10 Hz).
inline void MakeKitti(const std::string& dir, int n, int w = 320, int h = 96) {
  WriteImages(dir + "/image_0", n, w, h, 1, Zero6);
  std::string times;
  for (int i = 0; i < n; ++i) times += std::to_string(i * 0.1) + "\n";
  WriteText(dir + "/times.txt", times);
}

/// TUM RGB-D: rgb/<t>.png, rgb.txt "timestamp path" with comments (30 Hz from t0).
inline void MakeTum(const std::string& dir, int n, double t0 = 1305031102.175304, int w = 320, int h = 240) {
  std::string index = "# color images\n# file: 'rgbd_dataset'\n# timestamp filename\n";
  std::filesystem::create_directories(dir + "/rgb");
  for (int i = 0; i < n; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "%.6f", t0 + i / 30.0);
    cv::imwrite(dir + "/rgb/" + name + ".png", MakeImage(w, h, 3, i));
    index += std::string(name) + " rgb/" + name + ".png\n";
  }
  WriteText(dir + "/rgb.txt", index);
}

/// EuRoC MAV: mav0/cam0/data.csv "#timestamp [ns],filename", mav0/cam0/data/<ns>.png (20 Hz).
inline void MakeEuroc(const std::string& dir, int n, int64_t t0_ns = 1403636579763555584LL,
                      int w = 376, int h = 240) {
  const std::string cam = dir + "/mav0/cam0";
  std::string index = "#timestamp [ns],filename\r\n";
  std::filesystem::create_directories(cam + "/data");
  for (int i = 0; i < n; ++i) {
    const std::string t = std::to_string(t0_ns + i * 50000000LL);
    cv::imwrite(cam + "/data/" + t + ".png", MakeImage(w, h, 1, i));
    index += t + "," + t + ".png\r\n";
  }
  WriteText(cam + "/data.csv", index);
}

}  // namespace evp::test
