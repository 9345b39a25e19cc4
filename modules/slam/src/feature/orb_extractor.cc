#include "evp/slam/feature/orb_extractor.h"

#include <opencv2/core/hal/interface.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "brief_pattern.h"
#include "quadtree.h"

namespace evp::slam {
namespace {

// FAST-9/16 needs this many pixels around a corner; cv::FAST never reports corners closer
// to the border of the image it is given.
constexpr int kFastRadius = 3;
// Bits per descriptor.
constexpr int kBriefTests = 8 * kOrbDescriptorBytes;

// Intensity-centroid orientation (Rosin) over the circular patch, degrees in [0, 360).
float IcAngle(const cv::Mat& image, const cv::Point2f& pt, const std::vector<int>& umax) {
  const int half = static_cast<int>(umax.size()) - 1;
  const uchar* center = image.ptr<uchar>(cvRound(pt.y)) + cvRound(pt.x);
  const int step = static_cast<int>(image.step1());
  int m01 = 0, m10 = 0;
  for (int u = -half; u <= half; ++u) m10 += u * center[u];
  for (int v = 1; v <= half; ++v) {
    int v_sum = 0;
    const int d = umax[v];
    const uchar* below = center + v * step;
    const uchar* above = center - v * step;
    for (int u = -d; u <= d; ++u) {
      const int plus = below[u], minus = above[u];
      v_sum += plus - minus;
      m10 += u * (plus + minus);
    }
    m01 += v * v_sum;
  }
  return cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
}

}  // namespace

OrbExtractor::OrbExtractor(const OrbOptions& options) : options_(options) {
  options_.Check();
  const int n = options_.num_levels;
  scales_ = ScaleLevels::Make(n, options_.scale_factor);

  // Geometric series of per-level quotas (ORB-SLAM2).
  features_per_level_.assign(n, 0);
  const double factor = 1.0 / options_.scale_factor;
  double desired = options_.num_features * (1.0 - factor) / (1.0 - std::pow(factor, n));
  int sum = 0;
  for (int l = 0; l + 1 < n; ++l) {
    features_per_level_[l] = static_cast<int>(std::lround(desired));
    sum += features_per_level_[l];
    desired *= factor;
  }
  features_per_level_[n - 1] = std::max(options_.num_features - sum, 0);

  // Circular patch: (u, v) is inside iff u^2 + v^2 <= r^2 + r (symmetric in u and v).
  const int half = options_.patch_size / 2;
  umax_.resize(half + 1);
  for (int v = 0; v <= half; ++v) {
    umax_[v] = static_cast<int>(std::floor(std::sqrt(double(half * half + half - v * v))));
  }

  pattern_ = internal::MakeBriefPattern(options_.patch_size, kBriefTests);
  float max_r = 0.0f;
  for (const cv::Point2f& p : pattern_) max_r = std::max(max_r, std::hypot(p.x, p.y));
  // Keypoints lie at least edge_threshold px inside the level, so the rotated pattern
  // (rounded offsets up to ceil(max_r)) only needs a border when the edge is thinner.
  const int reach = static_cast<int>(std::ceil(max_r));
  pattern_pad_ = options_.edge_threshold > reach ? 0 : reach + 1 - options_.edge_threshold;
  pyramid_.resize(n);
  padded_.resize(n);
  blurred_.resize(n);
}

int OrbExtractor::min_image_size() const { return 2 * options_.edge_threshold + 1; }

bool OrbExtractor::Extract(const cv::Mat& gray, std::vector<cv::KeyPoint>* keypoints,
                           cv::Mat* descriptors, std::string* error) {
  keypoints->clear();
  *descriptors = cv::Mat(0, kOrbDescriptorBytes, CV_8U);
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (gray.empty()) return fail("ORB extractor: empty image");
  if (gray.dims != 2 || gray.type() != CV_8UC1) {
    return fail("ORB extractor: expected an 8-bit single-channel (CV_8UC1) image, got " +
                cv::typeToString(gray.type()) + " with " + std::to_string(gray.dims) + " dims");
  }
  if (gray.cols < min_image_size() || gray.rows < min_image_size()) {
    return fail("ORB extractor: image " + std::to_string(gray.cols) + "x" +
                std::to_string(gray.rows) + " is smaller than the minimum " +
                std::to_string(min_image_size()) + " px per side");
  }

  BuildPyramid(gray);
  std::vector<std::vector<cv::KeyPoint>> per_level(options_.num_levels);
  int total = 0;
  for (int l = 0; l < options_.num_levels; ++l) {
    DetectLevel(l, &per_level[l]);
    total += static_cast<int>(per_level[l].size());
  }
  descriptors->create(total, kOrbDescriptorBytes, CV_8U);
  keypoints->reserve(total);
  int row = 0;
  const double w0 = gray.cols, h0 = gray.rows;
  for (int l = 0; l < options_.num_levels; ++l) {
    const std::vector<cv::KeyPoint>& kps = per_level[l];
    if (kps.empty()) continue;
    cv::Mat rows = descriptors->rowRange(row, row + static_cast<int>(kps.size()));
    DescribeLevel(l, kps, &rows);
    row += static_cast<int>(kps.size());
    // Level pixel centres map to level-0 pixel centres: x0 + 0.5 = (x_l + 0.5) * w0 / w_l.
    const float sx = static_cast<float>(w0 / pyramid_[l].cols);
    const float sy = static_cast<float>(h0 / pyramid_[l].rows);
    for (cv::KeyPoint kp : kps) {
      kp.pt.x = (kp.pt.x + 0.5f) * sx - 0.5f;
      kp.pt.y = (kp.pt.y + 0.5f) * sy - 0.5f;
      keypoints->push_back(kp);
    }
  }
  return true;
}

void OrbExtractor::BuildPyramid(const cv::Mat& gray) {
  gray.copyTo(pyramid_[0]);
  for (int l = 1; l < options_.num_levels; ++l) {
    const cv::Size size(std::max(1, cvRound(gray.cols * scales_.inv_scale[l])),
                        std::max(1, cvRound(gray.rows * scales_.inv_scale[l])));
    cv::resize(pyramid_[l - 1], pyramid_[l], size, 0, 0, cv::INTER_LINEAR);
  }
}

void OrbExtractor::DetectLevel(int level, std::vector<cv::KeyPoint>* out) {
  out->clear();
  const cv::Mat& image = pyramid_[level];
  // Search region: corners at least edge_threshold px from the border (ORB-SLAM2's
  // [EDGE_THRESHOLD - 3, size - EDGE_THRESHOLD + 3) with FAST's 3 px margin).
  const int min_x = options_.edge_threshold - kFastRadius;
  const int min_y = min_x;
  const int width = image.cols - options_.edge_threshold + kFastRadius - min_x;
  const int height = image.rows - options_.edge_threshold + kFastRadius - min_y;
  if (width <= 2 * kFastRadius || height <= 2 * kFastRadius) return;
  const int quota = features_per_level_[level];
  if (quota <= 0) return;

  const int cols = std::max(1, width / options_.cell_size_px);
  const int rows = std::max(1, height / options_.cell_size_px);
  const int cell_w = (width + cols - 1) / cols;
  const int cell_h = (height + rows - 1) / rows;

  // FAST with the initial threshold on the whole region, bucketed by cell (equivalent to
  // ORB-SLAM2's per-cell calls apart from non-maximum suppression across cell borders).
  const cv::Mat region = image(cv::Rect(min_x, min_y, width, height));
  candidates_.clear();
  cv::FAST(region, candidates_, options_.fast_threshold_initial, true);
  std::vector<unsigned char> has_corner(static_cast<std::size_t>(cols) * rows, 0);
  auto cell_of = [&](const cv::Point2f& p, int* c, int* r) {
    *c = std::min(cols - 1, std::max(0, (static_cast<int>(p.x) - kFastRadius) / cell_w));
    *r = std::min(rows - 1, std::max(0, (static_cast<int>(p.y) - kFastRadius) / cell_h));
  };
  for (const cv::KeyPoint& kp : candidates_) {
    int c, r;
    cell_of(kp.pt, &c, &r);
    has_corner[static_cast<std::size_t>(r) * cols + c] = 1;
  }
  // Cells without a corner: retry with the minimum threshold on the cell alone.
  if (options_.fast_threshold_min < options_.fast_threshold_initial) {
    for (int r = 0; r < rows; ++r) {
      const int y0 = r * cell_h;
      if (y0 >= height - 2 * kFastRadius) continue;
      const int y1 = std::min(y0 + cell_h + 2 * kFastRadius, height);
      for (int c = 0; c < cols; ++c) {
        if (has_corner[static_cast<std::size_t>(r) * cols + c]) continue;
        const int x0 = c * cell_w;
        if (x0 >= width - 2 * kFastRadius) continue;
        const int x1 = std::min(x0 + cell_w + 2 * kFastRadius, width);
        cell_candidates_.clear();
        cv::FAST(region(cv::Rect(x0, y0, x1 - x0, y1 - y0)), cell_candidates_,
                 options_.fast_threshold_min, true);
        for (cv::KeyPoint kp : cell_candidates_) {
          kp.pt.x += static_cast<float>(x0);
          kp.pt.y += static_cast<float>(y0);
          candidates_.push_back(kp);
        }
      }
    }
  }

  internal::QuadtreeBuffers buffers;
  std::vector<int> kept;
  internal::DistributeQuadtree(candidates_, static_cast<float>(width), static_cast<float>(height),
                               quota, &buffers, &kept);
  out->reserve(kept.size());
  const float size = static_cast<float>(options_.patch_size) * scales_.scale[level];
  for (int k : kept) {
    cv::KeyPoint kp = candidates_[k];
    kp.pt.x += static_cast<float>(min_x);
    kp.pt.y += static_cast<float>(min_y);
    kp.octave = level;
    kp.size = size;
    kp.angle = IcAngle(image, kp.pt, umax_);
    out->push_back(kp);
  }
}

void OrbExtractor::DescribeLevel(int level, const std::vector<cv::KeyPoint>& kps, cv::Mat* out) {
  const int pad = pattern_pad_;
  const cv::Size kernel(options_.blur_kernel_size, options_.blur_kernel_size);
  cv::Mat& blurred = blurred_[level];
  if (pad > 0) {
    cv::copyMakeBorder(pyramid_[level], padded_[level], pad, pad, pad, pad, cv::BORDER_REFLECT_101);
    cv::GaussianBlur(padded_[level], blurred, kernel, options_.blur_sigma, options_.blur_sigma,
                     cv::BORDER_REFLECT_101);
  } else {
    cv::GaussianBlur(pyramid_[level], blurred, kernel, options_.blur_sigma, options_.blur_sigma,
                     cv::BORDER_REFLECT_101);
  }
  const int step = static_cast<int>(blurred.step1());
  const int n_points = static_cast<int>(pattern_.size());
  // Pattern coordinates as separate arrays for the vectorised rotation below.
  std::vector<float> px(n_points), py(n_points);
  for (int j = 0; j < n_points; ++j) {
    px[j] = pattern_[j].x;
    py[j] = pattern_[j].y;
  }
  std::vector<int> offsets(n_points);
  for (std::size_t i = 0; i < kps.size(); ++i) {
    const cv::KeyPoint& kp = kps[i];
    const float angle = kp.angle * static_cast<float>(CV_PI / 180.0);
    const float a = std::cos(angle), b = std::sin(angle);
    // offset = round(x b + y a) * step + round(x a - y b): the pattern rotated by the angle.
    int j = 0;
#if CV_SIMD128
    const cv::v_float32x4 va = cv::v_setall_f32(a), vb = cv::v_setall_f32(b);
    const cv::v_int32x4 vstep = cv::v_setall_s32(step);
    for (; j + 4 <= n_points; j += 4) {
      const cv::v_float32x4 x = cv::v_load(px.data() + j), y = cv::v_load(py.data() + j);
      const cv::v_int32x4 row = cv::v_round(x * vb + y * va);
      const cv::v_int32x4 col = cv::v_round(x * va - y * vb);
      cv::v_store(offsets.data() + j, row * vstep + col);
    }
#endif
    for (; j < n_points; ++j) {
      offsets[j] = cvRound(px[j] * b + py[j] * a) * step + cvRound(px[j] * a - py[j] * b);
    }
    const uchar* center = blurred.ptr<uchar>(cvRound(kp.pt.y) + pad) + cvRound(kp.pt.x) + pad;
    uchar* desc = out->ptr<uchar>(static_cast<int>(i));
    for (int byte = 0; byte < kOrbDescriptorBytes; ++byte) {
      int value = 0;
      for (int bit = 0; bit < 8; ++bit) {
        const int t = 2 * (8 * byte + bit);
        value |= (center[offsets[t]] < center[offsets[t + 1]]) << bit;
      }
      desc[byte] = static_cast<uchar>(value);
    }
  }
}

}  // namespace evp::slam
