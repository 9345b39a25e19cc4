#include "brief_pattern.h"

#include <cmath>
#include <cstdint>
#include <set>
#include <tuple>

namespace evp::slam::internal {
namespace {

// Fixed seed of the pattern: changing it changes every descriptor (and invalidates maps).
constexpr uint64_t kPatternSeed = 0x5eed0f0b1e5ULL;

// splitmix64: a tiny portable generator (std:: distributions differ between libraries).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in (0, 1).
  double Uniform() {
    return (static_cast<double>(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  // Standard normal (Box-Muller, one value per call).
  double Normal() {
    const double u1 = Uniform();
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace

std::vector<cv::Point2f> MakeBriefPattern(int patch_size, int num_tests) {
  SplitMix64 rng(kPatternSeed);
  const double sigma = patch_size / 5.0;
  const int limit = patch_size / 2 - 2;
  auto sample = [&]() {
    for (;;) {
      const int x = static_cast<int>(std::lround(sigma * rng.Normal()));
      const int y = static_cast<int>(std::lround(sigma * rng.Normal()));
      if (std::abs(x) <= limit && std::abs(y) <= limit) return cv::Point(x, y);
    }
  };
  std::set<std::tuple<int, int, int, int>> used;
  std::vector<cv::Point2f> pattern;
  pattern.reserve(2 * num_tests);
  while (static_cast<int>(pattern.size()) < 2 * num_tests) {
    const cv::Point p = sample();
    const cv::Point q = sample();
    if (p == q) continue;
    if (!used.insert({p.x, p.y, q.x, q.y}).second || used.count({q.x, q.y, p.x, p.y}) > 0) {
      continue;
    }
    pattern.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    pattern.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
  }
  return pattern;
}

}  // namespace evp::slam::internal
