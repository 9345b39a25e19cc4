#pragma once
/// Hamming distance between 256-bit ORB descriptors.

#include <cstdint>
#include <cstring>
#include <opencv2/core.hpp>

namespace evp::slam {

/// Bits set in `x`. Uses the popcount instruction where the build target has one (x86 with
/// -mpopcnt or -march=x86-64-v2 and up, ARM64), else a branch-free bit-slicing count (the
/// generic builtin would call a slow table-based library routine on baseline x86-64).
inline int PopCount64(uint64_t x) {
#if defined(__POPCNT__) || defined(__aarch64__) || !defined(__x86_64__)
  return __builtin_popcountll(x);
#else
  x = x - ((x >> 1) & 0x5555555555555555ULL);
  x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
  x = (x + (x >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
  return static_cast<int>((x * 0x0101010101010101ULL) >> 56);
#endif
}

/// Number of differing bits between two 32-byte descriptors (any alignment).
inline int HammingDistance(const uint8_t* a, const uint8_t* b) {
  int dist = 0;
  for (int w = 0; w < 4; ++w) {
    uint64_t x, y;
    std::memcpy(&x, a + 8 * w, 8);
    std::memcpy(&y, b + 8 * w, 8);
    dist += PopCount64(x ^ y);
  }
  return dist;
}

/// True if `d` holds at least `rows` ORB descriptors (CV_8UC1, 32 columns); any matrix passes
/// for rows == 0. The matchers abort on violations (a programmer error, not bad input).
inline bool IsDescriptorMatrix(const cv::Mat& d, int rows) {
  return rows == 0 || (d.type() == CV_8UC1 && d.cols == 32 && d.rows >= rows);
}

/// Hamming distance between row `row_a` of `a` and row `row_b` of `b` (N x 32 CV_8U each).
inline int HammingDistance(const cv::Mat& a, int row_a, const cv::Mat& b, int row_b) {
  return HammingDistance(a.ptr<uint8_t>(row_a), b.ptr<uint8_t>(row_b));
}

/// Hamming distance between two single-row 1 x 32 CV_8U descriptors (ORB-SLAM's
/// DescriptorDistance).
inline int HammingDistance(const cv::Mat& a, const cv::Mat& b) {
  return HammingDistance(a.ptr<uint8_t>(0), b.ptr<uint8_t>(0));
}

}  // namespace evp::slam
