#pragma once
/// Two-view reconstruction for map initialisation (ORB-SLAM's initializer): RANSAC for H and F,
/// model selection by Torr's GRIC (default) or ORB-SLAM's R_H = S_H / (S_H + S_F), motion from H (Faugeras' 8 solutions) or from F
/// (E = K^T F K, 4 solutions), each solution scored by the number of well triangulated points
/// (positive depth in both views, reprojection error, parallax).
///
/// Scale is free: `cam2_from_cam1.translation()` has unit norm and `points_in_cam1` share that
/// scale. The caller (initializer) rescales, e.g. by the median depth or by a range sensor.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/camera/pinhole_intrinsics.h"
#include "evp/slam/solve/two_view_ransac.h"

namespace evp::slam {

/// Options of ReconstructTwoView.
struct TwoViewOptions {
  TwoViewRansacOptions ransac;            ///< H / F RANSAC
  /// "gric": pick the model with the lower GRIC (Torr 1998) over all matches; "ratio":
  /// ORB-SLAM's rule R_H > homography_ratio. With 1 px noise in both images and sigma = 1 the
  /// ratio of a perfect plane is itself only about 0.43-0.47 (H's 2D transfer error against F's
  /// 1D line distance), so "ratio" is marginal on flat ground; GRIC separates them clearly.
  std::string model_selection = "gric";
  double homography_ratio = 0.45;         ///< "ratio": pick H when S_H / (S_H + S_F) > this
  double min_parallax_deg = 1.0;          ///< required parallax of the accepted solution, deg
  int min_triangulated = 50;              ///< required good triangulated points, count
  double min_triangulated_fraction = 0.9; ///< ... and at least this fraction of model inliers
  double second_best_ratio = 0.75;        ///< reject if 2nd best solution has >= ratio * best
  /// max squared reprojection error / sigma^2 of a triangulated point in each view (ORB-SLAM
  /// uses 4.0; 5.991, the 2-dof 95 % quantile, keeps ~90 % of true matches at noise = sigma), chi2
  double reprojection_chi2 = 5.991;
  double max_cos_parallax_point = 0.99998;///< a point counts as well conditioned below this
  /// Homography path, downward camera: discard motion hypotheses whose plane normal is tilted
  /// more than this from the optical axis of camera 1 (resolves the two-fold planar ambiguity
  /// at small baselines, where ORB-SLAM's count rule alone rejects). 0 = off (ORB-SLAM
  /// behaviour; use it for cameras not looking at the ground plane), deg.
  double max_plane_tilt_deg = 45.0;

  template <class V>
  void Fields(V& v) {
    v("ransac", ransac, "");
    v("model_selection", model_selection, "gric|ratio");
    v("homography_ratio", homography_ratio, "ratio");
    v("min_parallax_deg", min_parallax_deg, "deg");
    v("min_triangulated", min_triangulated, "count");
    v("min_triangulated_fraction", min_triangulated_fraction, "ratio");
    v("second_best_ratio", second_best_ratio, "ratio");
    v("reprojection_chi2", reprojection_chi2, "chi2");
    v("max_cos_parallax_point", max_cos_parallax_point, "cosine");
    v("max_plane_tilt_deg", max_plane_tilt_deg, "deg");
  }
  void Check() const {
    ransac.Check();
    EVP_CONFIG_CHECK(model_selection == "gric" || model_selection == "ratio",
                     "model_selection must be gric or ratio");
    EVP_CONFIG_CHECK(homography_ratio > 0 && homography_ratio < 1,
                     "homography_ratio must be in (0, 1)");
    EVP_CONFIG_CHECK(min_parallax_deg >= 0 && min_parallax_deg < 90,
                     "min_parallax_deg must be in [0, 90)");
    EVP_CONFIG_CHECK(min_triangulated >= 1, "min_triangulated must be >= 1");
    EVP_CONFIG_CHECK(min_triangulated_fraction >= 0 && min_triangulated_fraction <= 1,
                     "min_triangulated_fraction must be in [0, 1]");
    EVP_CONFIG_CHECK(second_best_ratio > 0 && second_best_ratio <= 1,
                     "second_best_ratio must be in (0, 1]");
    EVP_CONFIG_CHECK(reprojection_chi2 > 0, "reprojection_chi2 must be > 0");
    EVP_CONFIG_CHECK(max_cos_parallax_point > 0 && max_cos_parallax_point <= 1,
                     "max_cos_parallax_point must be in (0, 1]");
    EVP_CONFIG_CHECK(max_plane_tilt_deg >= 0 && max_plane_tilt_deg <= 90,
                     "max_plane_tilt_deg must be in [0, 90]");
  }
};

/// Which model explained the two views.
enum class TwoViewModel { kHomography, kFundamental };

/// Why a reconstruction failed (for logs and counters).
enum class TwoViewFailure {
  kNone,
  kBadInput,            ///< sizes differ, < 8 matches, non-finite values, bad intrinsics
  kNoModel,             ///< RANSAC found neither H nor F
  kAmbiguous,           ///< several motion hypotheses explain the data about equally well
  kTooFewTriangulated,  ///< the best hypothesis triangulates too few points
  kLowParallax,         ///< the best hypothesis has too little parallax
};

/// A successful two-view reconstruction. Vectors have one entry per input match.
struct TwoViewReconstruction {
  TwoViewModel model = TwoViewModel::kHomography;
  Eigen::Isometry3d cam2_from_cam1 = Eigen::Isometry3d::Identity();  ///< |translation| = 1
  std::vector<Eigen::Vector3d> points_in_cam1;  ///< valid where triangulated[i], same scale as t
  std::vector<bool> triangulated;   ///< good point: inlier, depth > 0, reprojects, parallax ok
  std::vector<bool> model_inliers;  ///< inliers of the selected model
  int num_triangulated = 0;         ///< count of triangulated[i]
  double parallax_deg = 0.0;        ///< parallax of the solution (ORB-SLAM: 50th smallest), deg
  double score_homography = 0.0;    ///< S_H
  double score_fundamental = 0.0;   ///< S_F
  double ratio_homography = 0.0;    ///< R_H = S_H / (S_H + S_F)
  double gric_homography = 0.0;     ///< GRIC of the RANSAC homography (lower is better)
  double gric_fundamental = 0.0;    ///< GRIC of the RANSAC fundamental matrix
};

/// Full initialisation from matched undistorted pixels `px1[i] <-> px2[i]` (same length >= 8).
/// `sigma_px[i]` is the position uncertainty of match i (ORB level scale; empty = 1 px for all).
/// Deterministic for a given `seed` (also when options.ransac.concurrent). Returns nullopt on
/// failure (reason in `*failure` if given). Never throws on bad data. Any thread.
std::optional<TwoViewReconstruction> ReconstructTwoView(const TwoViewOptions& options,
                                                        const PinholeIntrinsics& intrinsics,
                                                        const std::vector<Eigen::Vector2d>& px1,
                                                        const std::vector<Eigen::Vector2d>& px2,
                                                        const std::vector<double>& sigma_px,
                                                        uint32_t seed,
                                                        TwoViewFailure* failure = nullptr);

/// Motion and structure from a homography H21 (px2 ~ H21 px1): decomposes it into its (up to)
/// 8 motion hypotheses (Faugeras), drops those whose plane is tilted more than
/// max_plane_tilt_deg (if set), and keeps the one with the most good points among `inliers`,
/// if it is clearly better than the second and meets parallax / count limits. Score fields of
/// the result are left 0.
std::optional<TwoViewReconstruction> ReconstructFromHomography(
    const TwoViewOptions& options, const PinholeIntrinsics& intrinsics, const Eigen::Matrix3d& h21,
    const std::vector<Eigen::Vector2d>& px1, const std::vector<Eigen::Vector2d>& px2,
    const std::vector<bool>& inliers, const std::vector<double>& sigma_px,
    TwoViewFailure* failure = nullptr);

/// Motion and structure from a fundamental matrix F21 (px2^T F21 px1 = 0): E = K^T F K, its
/// 4 (R, t) hypotheses, same checks and selection as ReconstructFromHomography.
std::optional<TwoViewReconstruction> ReconstructFromFundamental(
    const TwoViewOptions& options, const PinholeIntrinsics& intrinsics, const Eigen::Matrix3d& f21,
    const std::vector<Eigen::Vector2d>& px1, const std::vector<Eigen::Vector2d>& px2,
    const std::vector<bool>& inliers, const std::vector<double>& sigma_px,
    TwoViewFailure* failure = nullptr);

}  // namespace evp::slam
