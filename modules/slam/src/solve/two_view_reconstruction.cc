#include "evp/slam/solve/two_view_reconstruction.h"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>

#include "evp/slam/solve/triangulation.h"

namespace evp::slam {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

void SetFailure(TwoViewFailure* failure, TwoViewFailure value) {
  if (failure) *failure = value;
}

bool ValidIntrinsics(const PinholeIntrinsics& k) {
  return std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) &&
         std::isfinite(k.cy) && k.fx > 0 && k.fy > 0;
}

/// One motion hypothesis checked against the matches (ORB-SLAM's CheckRT).
struct HypothesisCheck {
  int num_good = 0;
  double parallax_deg = 0.0;
  std::vector<Eigen::Vector3d> points_in_cam1;
  std::vector<bool> triangulated;
};

HypothesisCheck CheckMotion(const TwoViewOptions& options, const PinholeIntrinsics& k,
                            const Eigen::Matrix3d& r21, const Eigen::Vector3d& t21,
                            const std::vector<Eigen::Vector2d>& px1,
                            const std::vector<Eigen::Vector2d>& px2,
                            const std::vector<bool>& inliers, const std::vector<double>& sigma_px) {
  const int n = static_cast<int>(px1.size());
  HypothesisCheck out;
  out.points_in_cam1.assign(n, Eigen::Vector3d::Zero());
  out.triangulated.assign(n, false);
  Eigen::Matrix<double, 3, 4> p1 = Eigen::Matrix<double, 3, 4>::Zero();
  p1.leftCols<3>().setIdentity();
  Eigen::Matrix<double, 3, 4> p2;
  p2.leftCols<3>() = r21;
  p2.col(3) = t21;
  const Eigen::Vector3d o2 = -r21.transpose() * t21;  // centre of camera 2 in camera 1
  std::vector<double> cos_parallax;
  cos_parallax.reserve(n);
  for (int i = 0; i < n; ++i) {
    if (!inliers[i]) continue;
    const Eigen::Vector3d xn1 = k.Unproject(px1[i]);
    const Eigen::Vector3d xn2 = k.Unproject(px2[i]);
    const auto x = TriangulateLinear(p1, p2, xn1.head<2>(), xn2.head<2>());
    if (!x) continue;
    const Eigen::Vector3d n1 = *x;
    const Eigen::Vector3d n2 = *x - o2;
    const double cosp = n1.dot(n2) / (n1.norm() * n2.norm());
    // Points with nearly parallel rays may lie "behind" by noise; they are kept but not flagged.
    const bool well_conditioned = cosp < options.max_cos_parallax_point;
    if (x->z() <= 0 && well_conditioned) continue;
    const Eigen::Vector3d x2 = r21 * *x + t21;
    if (x2.z() <= 0 && well_conditioned) continue;
    if (x->z() <= 0 || x2.z() <= 0) continue;  // cannot reproject
    const double s2 = sigma_px[i] * sigma_px[i];
    const double th = options.reprojection_chi2 * s2;
    if ((k.Project(*x) - px1[i]).squaredNorm() > th) continue;
    if ((k.Project(x2) - px2[i]).squaredNorm() > th) continue;
    cos_parallax.push_back(cosp);
    out.points_in_cam1[i] = *x;
    ++out.num_good;
    if (well_conditioned) out.triangulated[i] = true;
  }
  if (!cos_parallax.empty()) {
    std::sort(cos_parallax.begin(), cos_parallax.end());
    const size_t idx = std::min<size_t>(50, cos_parallax.size() - 1);
    out.parallax_deg = std::acos(std::clamp(cos_parallax[idx], -1.0, 1.0)) * kRadToDeg;
  }
  return out;
}

struct Motion {
  Eigen::Matrix3d r21;
  Eigen::Vector3d t21;
  Eigen::Vector3d plane_normal_in_cam1 = Eigen::Vector3d::Zero();  ///< zero if none (F)
};

bool CheckInputs(const PinholeIntrinsics& k, const std::vector<Eigen::Vector2d>& px1,
                 const std::vector<Eigen::Vector2d>& px2, const std::vector<bool>& inliers,
                 const std::vector<double>& sigma_px) {
  if (!ValidIntrinsics(k) || px1.size() != px2.size() || inliers.size() != px1.size() ||
      sigma_px.size() != px1.size()) {
    return false;
  }
  for (size_t i = 0; i < px1.size(); ++i) {
    if (!px1[i].allFinite() || !px2[i].allFinite() || !(sigma_px[i] > 0) ||
        !std::isfinite(sigma_px[i])) {
      return false;
    }
  }
  return true;
}

// Picks the hypothesis with the most good points, if unambiguous and well conditioned.
std::optional<TwoViewReconstruction> SelectMotion(const TwoViewOptions& options,
                                                  const PinholeIntrinsics& k,
                                                  const std::vector<Motion>& motions,
                                                  const std::vector<Eigen::Vector2d>& px1,
                                                  const std::vector<Eigen::Vector2d>& px2,
                                                  const std::vector<bool>& inliers,
                                                  const std::vector<double>& sigma_px,
                                                  TwoViewModel model, TwoViewFailure* failure) {
  const int num_inliers = static_cast<int>(std::count(inliers.begin(), inliers.end(), true));
  int best = -1, best_good = 0, second_good = 0;
  std::vector<HypothesisCheck> checks;
  checks.reserve(motions.size());
  const double min_cos_tilt = std::cos(options.max_plane_tilt_deg / kRadToDeg);
  for (const auto& m : motions) {
    if (options.max_plane_tilt_deg > 0 && m.plane_normal_in_cam1.norm() > 0.5 &&
        std::abs(m.plane_normal_in_cam1.normalized().z()) < min_cos_tilt) {
      checks.emplace_back();  // implausible plane for a downward camera: zero good points
      continue;
    }
    checks.push_back(CheckMotion(options, k, m.r21, m.t21, px1, px2, inliers, sigma_px));
    const int good = checks.back().num_good;
    if (good > best_good) {
      second_good = best_good;
      best_good = good;
      best = static_cast<int>(checks.size()) - 1;
    } else if (good > second_good) {
      second_good = good;
    }
  }
  const int min_good = std::max(
      options.min_triangulated,
      static_cast<int>(std::ceil(options.min_triangulated_fraction * num_inliers)));
  if (best < 0 || best_good < min_good) {
    SetFailure(failure, TwoViewFailure::kTooFewTriangulated);
    return std::nullopt;
  }
  if (second_good >= options.second_best_ratio * best_good) {
    SetFailure(failure, TwoViewFailure::kAmbiguous);
    return std::nullopt;
  }
  HypothesisCheck& c = checks[best];
  if (c.parallax_deg < options.min_parallax_deg) {
    SetFailure(failure, TwoViewFailure::kLowParallax);
    return std::nullopt;
  }
  TwoViewReconstruction out;
  out.model = model;
  out.cam2_from_cam1.linear() = motions[best].r21;
  out.cam2_from_cam1.translation() = motions[best].t21;
  out.points_in_cam1 = std::move(c.points_in_cam1);
  out.triangulated = std::move(c.triangulated);
  out.model_inliers = inliers;
  out.num_triangulated =
      static_cast<int>(std::count(out.triangulated.begin(), out.triangulated.end(), true));
  out.parallax_deg = c.parallax_deg;
  SetFailure(failure, TwoViewFailure::kNone);
  return out;
}

Eigen::Matrix3d OrthonormalizeRotation(const Eigen::Matrix3d& r) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d out = svd.matrixU() * svd.matrixV().transpose();
  if (out.determinant() < 0) out = -out;
  return out;
}

// Torr's GRIC: sum_i min(e_i^2 / sigma_i^2, l3 (r - d)) + l1 d n + l2 k with r = 4 (two 2D
// points), l1 = ln r, l2 = ln(r n), l3 = 2; e_i^2 approximates the squared 4D distance to the
// model manifold by a quarter of the sum of the two (transfer or point-line) squared errors.
double Gric(const std::vector<double>& e2_over_sigma2, int manifold_dim, int num_params) {
  const double r = 4.0;
  const double n = static_cast<double>(e2_over_sigma2.size());
  double sum = 0.0;
  for (double e2 : e2_over_sigma2) sum += std::min(e2, 2.0 * (r - manifold_dim));
  return sum + std::log(r) * manifold_dim * n + std::log(r * n) * num_params;
}

double GricHomography(const Eigen::Matrix3d& h21, const std::vector<Eigen::Vector2d>& px1,
                      const std::vector<Eigen::Vector2d>& px2,
                      const std::vector<double>& inv_sigma2) {
  const Eigen::Matrix3d h12 = h21.inverse();
  const double big = 1e9;
  std::vector<double> e2(px1.size());
  for (size_t i = 0; i < px1.size(); ++i) {
    const Eigen::Vector3d a = h21 * px1[i].homogeneous();
    const Eigen::Vector3d b = h12 * px2[i].homogeneous();
    if (std::abs(a.z()) < 1e-12 || std::abs(b.z()) < 1e-12) {
      e2[i] = big;
      continue;
    }
    e2[i] = 0.25 * ((px2[i] - a.hnormalized()).squaredNorm() +
                    (px1[i] - b.hnormalized()).squaredNorm()) *
            inv_sigma2[i];
  }
  return Gric(e2, 2, 8);
}

double GricFundamental(const Eigen::Matrix3d& f21, const std::vector<Eigen::Vector2d>& px1,
                       const std::vector<Eigen::Vector2d>& px2,
                       const std::vector<double>& inv_sigma2) {
  const double big = 1e9;
  std::vector<double> e2(px1.size());
  for (size_t i = 0; i < px1.size(); ++i) {
    const Eigen::Vector3d x1 = px1[i].homogeneous(), x2 = px2[i].homogeneous();
    const Eigen::Vector3d l2 = f21 * x1, l1 = f21.transpose() * x2;
    const double den2 = l2.head<2>().squaredNorm(), den1 = l1.head<2>().squaredNorm();
    if (den1 < 1e-24 || den2 < 1e-24) {
      e2[i] = big;
      continue;
    }
    const double num = x2.dot(l2);
    e2[i] = 0.25 * (num * num / den2 + num * num / den1) * inv_sigma2[i];
  }
  return Gric(e2, 3, 7);
}

}  // namespace

std::optional<TwoViewReconstruction> ReconstructFromHomography(
    const TwoViewOptions& options, const PinholeIntrinsics& intrinsics, const Eigen::Matrix3d& h21,
    const std::vector<Eigen::Vector2d>& px1, const std::vector<Eigen::Vector2d>& px2,
    const std::vector<bool>& inliers, const std::vector<double>& sigma_px,
    TwoViewFailure* failure) {
  if (!CheckInputs(intrinsics, px1, px2, inliers, sigma_px) || !h21.allFinite()) {
    SetFailure(failure, TwoViewFailure::kBadInput);
    return std::nullopt;
  }
  // Faugeras' decomposition of A = K^-1 H K = d R + t n^T (normalized camera coordinates).
  const Eigen::Matrix3d k = intrinsics.K();
  const Eigen::Matrix3d a = k.inverse() * h21 * k;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  const double s = u.determinant() * v.determinant();
  const double d1 = svd.singularValues()(0), d2 = svd.singularValues()(1),
               d3 = svd.singularValues()(2);
  // Equal singular values: no translation (pure rotation) or a degenerate H.
  if (!(d3 > 0) || d1 / d2 < 1.00001 || d2 / d3 < 1.00001) {
    SetFailure(failure, TwoViewFailure::kNoModel);
    return std::nullopt;
  }
  const double d1s = d1 * d1, d2s = d2 * d2, d3s = d3 * d3;
  const double aux1 = std::sqrt((d1s - d2s) / (d1s - d3s));
  const double aux3 = std::sqrt((d2s - d3s) / (d1s - d3s));
  const double x1[4] = {aux1, aux1, -aux1, -aux1};
  const double x3[4] = {aux3, -aux3, aux3, -aux3};

  std::vector<Motion> motions;
  motions.reserve(8);
  // d' = d2.
  const double aux_stheta = std::sqrt((d1s - d2s) * (d2s - d3s)) / ((d1 + d3) * d2);
  const double ctheta = (d2s + d1 * d3) / ((d1 + d3) * d2);
  const double stheta[4] = {aux_stheta, -aux_stheta, -aux_stheta, aux_stheta};
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d rp;
    rp << ctheta, 0, -stheta[i], 0, 1, 0, stheta[i], 0, ctheta;
    const Eigen::Vector3d tp = Eigen::Vector3d(x1[i], 0, -x3[i]) * (d1 - d3);
    const Eigen::Vector3d t = u * tp;
    const Eigen::Vector3d normal = v * Eigen::Vector3d(x1[i], 0, x3[i]);
    motions.push_back(
        {OrthonormalizeRotation(s * u * rp * v.transpose()), t.normalized(), normal});
  }
  // d' = -d2.
  const double aux_sphi = std::sqrt((d1s - d2s) * (d2s - d3s)) / ((d1 - d3) * d2);
  const double cphi = (d1 * d3 - d2s) / ((d1 - d3) * d2);
  const double sphi[4] = {aux_sphi, -aux_sphi, -aux_sphi, aux_sphi};
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d rp;
    rp << cphi, 0, sphi[i], 0, -1, 0, sphi[i], 0, -cphi;
    const Eigen::Vector3d tp = Eigen::Vector3d(x1[i], 0, x3[i]) * (d1 + d3);
    const Eigen::Vector3d t = u * tp;
    const Eigen::Vector3d normal = v * Eigen::Vector3d(x1[i], 0, x3[i]);
    motions.push_back(
        {OrthonormalizeRotation(s * u * rp * v.transpose()), t.normalized(), normal});
  }
  return SelectMotion(options, intrinsics, motions, px1, px2, inliers, sigma_px,
                      TwoViewModel::kHomography, failure);
}

std::optional<TwoViewReconstruction> ReconstructFromFundamental(
    const TwoViewOptions& options, const PinholeIntrinsics& intrinsics, const Eigen::Matrix3d& f21,
    const std::vector<Eigen::Vector2d>& px1, const std::vector<Eigen::Vector2d>& px2,
    const std::vector<bool>& inliers, const std::vector<double>& sigma_px,
    TwoViewFailure* failure) {
  if (!CheckInputs(intrinsics, px1, px2, inliers, sigma_px) || !f21.allFinite()) {
    SetFailure(failure, TwoViewFailure::kBadInput);
    return std::nullopt;
  }
  const Eigen::Matrix3d k = intrinsics.K();
  const Eigen::Matrix3d e = k.transpose() * f21 * k;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(e, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d vt = svd.matrixV().transpose();
  const Eigen::Vector3d t = u.col(2).normalized();
  Eigen::Matrix3d w;
  w << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix3d r1 = u * w * vt;
  if (r1.determinant() < 0) r1 = -r1;
  Eigen::Matrix3d r2 = u * w.transpose() * vt;
  if (r2.determinant() < 0) r2 = -r2;
  const Eigen::Vector3d none = Eigen::Vector3d::Zero();
  const std::vector<Motion> motions = {{r1, t, none}, {r2, t, none}, {r1, -t, none},
                                       {r2, -t, none}};
  return SelectMotion(options, intrinsics, motions, px1, px2, inliers, sigma_px,
                      TwoViewModel::kFundamental, failure);
}

std::optional<TwoViewReconstruction> ReconstructTwoView(const TwoViewOptions& options,
                                                        const PinholeIntrinsics& intrinsics,
                                                        const std::vector<Eigen::Vector2d>& px1,
                                                        const std::vector<Eigen::Vector2d>& px2,
                                                        const std::vector<double>& sigma_px,
                                                        uint32_t seed, TwoViewFailure* failure) {
  const size_t n = px1.size();
  if (n < 8 || px2.size() != n || (!sigma_px.empty() && sigma_px.size() != n) ||
      !ValidIntrinsics(intrinsics)) {
    SetFailure(failure, TwoViewFailure::kBadInput);
    return std::nullopt;
  }
  const std::vector<double> sigma = sigma_px.empty() ? std::vector<double>(n, 1.0) : sigma_px;
  std::vector<double> inv_sigma2(n);
  for (size_t i = 0; i < n; ++i) {
    if (!px1[i].allFinite() || !px2[i].allFinite() || !(sigma[i] > 0) ||
        !std::isfinite(sigma[i])) {
      SetFailure(failure, TwoViewFailure::kBadInput);
      return std::nullopt;
    }
    inv_sigma2[i] = 1.0 / (sigma[i] * sigma[i]);
  }
  const HomographyAndFundamental models =
      FindHomographyAndFundamental(options.ransac, px1, px2, inv_sigma2, seed);
  const double sh = models.homography ? models.homography->score.score : 0.0;
  const double sf = models.fundamental ? models.fundamental->score.score : 0.0;
  if (!(sh + sf > 0)) {
    SetFailure(failure, TwoViewFailure::kNoModel);
    return std::nullopt;
  }
  const double rh = sh / (sh + sf);
  const double inf = std::numeric_limits<double>::infinity();
  const double gric_h = models.homography
                            ? GricHomography(models.homography->matrix, px1, px2, inv_sigma2)
                            : inf;
  const double gric_f = models.fundamental
                            ? GricFundamental(models.fundamental->matrix, px1, px2, inv_sigma2)
                            : inf;
  const bool pick_h =
      options.model_selection == "ratio" ? rh > options.homography_ratio : gric_h < gric_f;
  std::optional<TwoViewReconstruction> out;
  if (pick_h) {
    if (!models.homography) {
      SetFailure(failure, TwoViewFailure::kNoModel);
      return std::nullopt;
    }
    out = ReconstructFromHomography(options, intrinsics, models.homography->matrix, px1, px2,
                                    models.homography->score.inliers, sigma, failure);
  } else {
    if (!models.fundamental) {
      SetFailure(failure, TwoViewFailure::kNoModel);
      return std::nullopt;
    }
    out = ReconstructFromFundamental(options, intrinsics, models.fundamental->matrix, px1, px2,
                                     models.fundamental->score.inliers, sigma, failure);
  }
  if (out) {
    out->score_homography = sh;
    out->score_fundamental = sf;
    out->ratio_homography = rh;
    out->gric_homography = gric_h;
    out->gric_fundamental = gric_f;
  }
  return out;
}

}  // namespace evp::slam
