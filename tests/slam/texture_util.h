#pragma once
// Test images for the SLAM front-end tests: a procedural texture (always available) and the
// shared data set images (tests skip cleanly when those are absent).

#include <cstdlib>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace evp::slam::testing {

/// A grey texture with structure at several scales: blurred noise octaves plus random filled
/// shapes and lines. Deterministic for a given seed.
inline cv::Mat MakeTexture(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc(height, width, CV_32F, cv::Scalar(0));
  for (int octave = 0; octave < 5; ++octave) {
    const int cell = 2 << octave;  // 2, 4, ..., 32 px
    cv::Mat noise(height / cell + 2, width / cell + 2, CV_32F);
    rng.fill(noise, cv::RNG::UNIFORM, -1.0, 1.0);
    cv::Mat up;
    cv::resize(noise, up, cv::Size(), cell, cell, cv::INTER_CUBIC);
    acc += up(cv::Rect(0, 0, width, height)) * (0.6 / (1 + octave));
  }
  cv::Mat img;
  acc.convertTo(img, CV_8U, 60.0, 128.0);
  const int shapes = width * height / 1500;
  for (int i = 0; i < shapes; ++i) {
    const cv::Point c(rng.uniform(0, width), rng.uniform(0, height));
    const int grey = rng.uniform(0, 256);
    switch (rng.uniform(0, 3)) {
      case 0:
        cv::circle(img, c, rng.uniform(2, 14), cv::Scalar(grey), cv::FILLED, cv::LINE_AA);
        break;
      case 1: {
        const cv::Point d(rng.uniform(3, 25), rng.uniform(3, 25));
        cv::rectangle(img, c, c + d, cv::Scalar(grey), cv::FILLED);
        break;
      }
      default: {
        const cv::Point d(rng.uniform(-30, 30), rng.uniform(-30, 30));
        cv::line(img, c, c + d, cv::Scalar(grey), rng.uniform(1, 4), cv::LINE_AA);
      }
    }
  }
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  return img;
}

/// $EVP_SHARED_DATA, or "" if unset.
inline std::string SharedDataDir() {
  const char* dir = std::getenv("EVP_SHARED_DATA");
  return dir ? dir : "";
}

/// A grey image from the shared data set (`relative` under $EVP_SHARED_DATA), or an empty
/// Mat if it is not there.
inline cv::Mat LoadSharedGray(const std::string& relative) {
  const std::string dir = SharedDataDir();
  if (dir.empty()) return {};
  return cv::imread(dir + "/" + relative, cv::IMREAD_GRAYSCALE);
}

}  // namespace evp::slam::testing
