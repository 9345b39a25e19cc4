#include "evp/slam/solve/two_view_ransac.h"

#include <future>
#include <random>
#include <system_error>

#include "evp/slam/solve/fundamental.h"
#include "evp/slam/solve/homography.h"

namespace evp::slam {
namespace {

bool ConsistentInput(const std::vector<Eigen::Vector2d>& px1,
                     const std::vector<Eigen::Vector2d>& px2,
                     const std::vector<double>& inv_sigma2,
                     const std::vector<std::array<int, 8>>& sets) {
  const int n = static_cast<int>(px1.size());
  if (n < 8 || px2.size() != px1.size() || inv_sigma2.size() != px1.size() || sets.empty()) {
    return false;
  }
  for (const auto& set : sets) {
    for (int idx : set) {
      if (idx < 0 || idx >= n) return false;
    }
  }
  return true;
}

// Shared RANSAC loop: `fit` maps 8 pairs to a model, `score` scores a model over all matches.
template <class Fit, class Score>
std::optional<TwoViewModelEstimate> RunRansac(const std::vector<Eigen::Vector2d>& px1,
                                              const std::vector<Eigen::Vector2d>& px2,
                                              const std::vector<std::array<int, 8>>& sets,
                                              Fit fit, Score score) {
  std::optional<TwoViewModelEstimate> best;
  std::vector<Eigen::Vector2d> s1(8), s2(8);
  for (const auto& set : sets) {
    for (int j = 0; j < 8; ++j) {
      s1[j] = px1[set[j]];
      s2[j] = px2[set[j]];
    }
    const std::optional<Eigen::Matrix3d> m = fit(s1, s2);
    if (!m) continue;
    TwoViewScore sc = score(*m);
    if (!best || sc.score > best->score.score) {
      best = TwoViewModelEstimate{*m, std::move(sc)};
    }
  }
  // Local optimization (LO-RANSAC): refit on the inliers of the best model while the score
  // improves. A minimal 8-point model carries the noise of its 8 points; the refit does not.
  for (int round = 0; best && round < 3; ++round) {
    std::vector<Eigen::Vector2d> in1, in2;
    for (size_t i = 0; i < px1.size(); ++i) {
      if (!best->score.inliers[i]) continue;
      in1.push_back(px1[i]);
      in2.push_back(px2[i]);
    }
    const std::optional<Eigen::Matrix3d> m = fit(in1, in2);
    if (!m) break;
    TwoViewScore sc = score(*m);
    if (!(sc.score > best->score.score)) break;
    best = TwoViewModelEstimate{*m, std::move(sc)};
  }
  return best;
}

}  // namespace

std::vector<std::array<int, 8>> DrawEightPointSets(int num_matches, int iterations,
                                                   uint32_t seed) {
  std::vector<std::array<int, 8>> sets;
  if (num_matches < 8 || iterations <= 0) return sets;
  std::mt19937 rng(seed);
  std::vector<int> pool(num_matches);
  sets.reserve(iterations);
  for (int it = 0; it < iterations; ++it) {
    for (int i = 0; i < num_matches; ++i) pool[i] = i;
    std::array<int, 8> set{};
    // Partial Fisher-Yates: 8 distinct indices.
    for (int j = 0; j < 8; ++j) {
      std::uniform_int_distribution<int> pick(j, num_matches - 1);
      const int k = pick(rng);
      std::swap(pool[j], pool[k]);
      set[j] = pool[j];
    }
    sets.push_back(set);
  }
  return sets;
}

std::optional<TwoViewModelEstimate> FindHomographyRansac(
    const TwoViewRansacOptions& options, const std::vector<Eigen::Vector2d>& px1,
    const std::vector<Eigen::Vector2d>& px2, const std::vector<double>& inv_sigma2,
    const std::vector<std::array<int, 8>>& sets) {
  if (!ConsistentInput(px1, px2, inv_sigma2, sets)) return std::nullopt;
  return RunRansac(
      px1, px2, sets,
      [](const auto& a, const auto& b) { return ComputeHomographyDlt(a, b); },
      [&](const Eigen::Matrix3d& h) {
        return ScoreHomography(h, px1, px2, inv_sigma2, options.chi2_homography);
      });
}

std::optional<TwoViewModelEstimate> FindFundamentalRansac(
    const TwoViewRansacOptions& options, const std::vector<Eigen::Vector2d>& px1,
    const std::vector<Eigen::Vector2d>& px2, const std::vector<double>& inv_sigma2,
    const std::vector<std::array<int, 8>>& sets) {
  if (!ConsistentInput(px1, px2, inv_sigma2, sets)) return std::nullopt;
  return RunRansac(
      px1, px2, sets,
      [](const auto& a, const auto& b) { return ComputeFundamental8Point(a, b); },
      [&](const Eigen::Matrix3d& f) {
        return ScoreFundamental(f, px1, px2, inv_sigma2, options.chi2_fundamental,
                                options.chi2_fundamental_score);
      });
}

HomographyAndFundamental FindHomographyAndFundamental(const TwoViewRansacOptions& options,
                                                      const std::vector<Eigen::Vector2d>& px1,
                                                      const std::vector<Eigen::Vector2d>& px2,
                                                      const std::vector<double>& inv_sigma2,
                                                      uint32_t seed) {
  HomographyAndFundamental out;
  const auto sets =
      DrawEightPointSets(static_cast<int>(px1.size()), options.iterations, seed);
  if (sets.empty()) return out;
  if (options.concurrent) {
    try {
      auto h = std::async(std::launch::async, [&] {
        return FindHomographyRansac(options, px1, px2, inv_sigma2, sets);
      });
      out.fundamental = FindFundamentalRansac(options, px1, px2, inv_sigma2, sets);
      out.homography = h.get();
      return out;
    } catch (const std::system_error&) {
      // No thread available: fall through to the sequential path (same result).
    }
  }
  {
    out.homography = FindHomographyRansac(options, px1, px2, inv_sigma2, sets);
    out.fundamental = FindFundamentalRansac(options, px1, px2, inv_sigma2, sets);
  }
  return out;
}

}  // namespace evp::slam
