#pragma once
// Internal: Hartley normalization of 2D points (centroid at 0, mean distance sqrt(2)).

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace evp::slam::internal {

/// The similarity T (3x3) with T * [x; 1] normalized, and the normalized points of `px`
/// restricted to `indices` (all if empty). nullopt if the points coincide or are not finite.
struct NormalizedPoints {
  Eigen::Matrix3d transform;
  std::vector<Eigen::Vector2d> points;
};

inline std::optional<NormalizedPoints> NormalizePoints(const std::vector<Eigen::Vector2d>& px) {
  if (px.empty()) return std::nullopt;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : px) {
    if (!p.allFinite()) return std::nullopt;
    mean += p;
  }
  mean /= static_cast<double>(px.size());
  double mean_dist = 0.0;
  for (const auto& p : px) mean_dist += (p - mean).norm();
  mean_dist /= static_cast<double>(px.size());
  if (!(mean_dist > 1e-9)) return std::nullopt;
  const double s = std::sqrt(2.0) / mean_dist;
  NormalizedPoints out;
  out.transform << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
  out.points.reserve(px.size());
  for (const auto& p : px) out.points.push_back(s * (p - mean));
  return out;
}

}  // namespace evp::slam::internal
