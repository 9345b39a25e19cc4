#pragma once
/// RANSAC for the homography and the fundamental matrix between two views, as in ORB-SLAM's
/// initializer: a fixed number of iterations over pre-drawn 8-point sets shared by both models
/// (deterministic for a given seed), optionally run concurrently.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/solve/two_view_score.h"

namespace evp::slam {

/// Options of the two-view RANSAC.
struct TwoViewRansacOptions {
  int iterations = 200;                  ///< RANSAC iterations (8-point sets drawn), count
  double chi2_homography = 5.991;        ///< inlier/score threshold of H (2 dof, 95%), chi2
  double chi2_fundamental = 3.841;       ///< inlier threshold of F (1 dof, 95%), chi2
  double chi2_fundamental_score = 5.991; ///< F's score is chi2_fundamental_score - chi2, chi2
  bool concurrent = true;                ///< estimate H and F concurrently (std::async)

  template <class V>
  void Fields(V& v) {
    v("iterations", iterations, "count");
    v("chi2_homography", chi2_homography, "chi2");
    v("chi2_fundamental", chi2_fundamental, "chi2");
    v("chi2_fundamental_score", chi2_fundamental_score, "chi2");
    v("concurrent", concurrent, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(iterations > 0, "two-view ransac iterations must be > 0");
    EVP_CONFIG_CHECK(chi2_homography > 0, "chi2_homography must be > 0");
    EVP_CONFIG_CHECK(chi2_fundamental > 0, "chi2_fundamental must be > 0");
    EVP_CONFIG_CHECK(chi2_fundamental_score >= chi2_fundamental,
                     "chi2_fundamental_score must be >= chi2_fundamental");
  }
};

/// A model found by RANSAC with its score over all matches.
struct TwoViewModelEstimate {
  Eigen::Matrix3d matrix = Eigen::Matrix3d::Zero();  ///< H21 or F21 (maps view 1 to view 2)
  TwoViewScore score;                                 ///< best score over the iterations
};

/// `iterations` sets of 8 distinct match indices in [0, num_matches), drawn with std::mt19937
/// seeded by `seed`. Empty if num_matches < 8.
std::vector<std::array<int, 8>> DrawEightPointSets(int num_matches, int iterations,
                                                   uint32_t seed);

/// The homography (normalized DLT on each set) with the best ScoreHomography, then refit on its
/// inliers while the score improves (local optimization, at most 3 refits). nullopt if no set
/// gave a model (e.g. all degenerate) or inputs are inconsistent in size. Any thread.
std::optional<TwoViewModelEstimate> FindHomographyRansac(
    const TwoViewRansacOptions& options, const std::vector<Eigen::Vector2d>& px1,
    const std::vector<Eigen::Vector2d>& px2, const std::vector<double>& inv_sigma2,
    const std::vector<std::array<int, 8>>& sets);

/// The fundamental matrix (normalized 8-point on each set) with the best ScoreFundamental, then
/// refit on its inliers while the score improves.
std::optional<TwoViewModelEstimate> FindFundamentalRansac(
    const TwoViewRansacOptions& options, const std::vector<Eigen::Vector2d>& px1,
    const std::vector<Eigen::Vector2d>& px2, const std::vector<double>& inv_sigma2,
    const std::vector<std::array<int, 8>>& sets);

/// Both models on the same sets; concurrently if options.concurrent.
struct HomographyAndFundamental {
  std::optional<TwoViewModelEstimate> homography;
  std::optional<TwoViewModelEstimate> fundamental;
};
HomographyAndFundamental FindHomographyAndFundamental(const TwoViewRansacOptions& options,
                                                      const std::vector<Eigen::Vector2d>& px1,
                                                      const std::vector<Eigen::Vector2d>& px2,
                                                      const std::vector<double>& inv_sigma2,
                                                      uint32_t seed);

}  // namespace evp::slam
