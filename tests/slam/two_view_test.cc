// Two-view geometry: H / F RANSAC, model selection and motion recovery on synthetic scenes seen by
// a downward camera over flat ground (the main use case) and over a volume.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "evp/slam/solve/fundamental.h"
#include "evp/slam/solve/homography.h"
#include "evp/slam/solve/two_view_ransac.h"
#include "evp/slam/solve/two_view_reconstruction.h"
#include "support/pose_matchers.h"
#include "support/synthetic_scene.h"

namespace evp::slam {
namespace {

constexpr double kDeg = M_PI / 180.0;

PinholeIntrinsics ToIntrinsics(const test::SyntheticCamera& c) {
  return PinholeIntrinsics{c.fx, c.fy, c.cx, c.cy};
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

struct Scene {
  test::SyntheticCamera camera;
  Eigen::Isometry3d cam1_from_world, cam2_from_world;
  std::vector<Eigen::Vector3d> points;
  test::TwoViewMatches matches;
  Eigen::Isometry3d cam2_from_cam1() const { return cam2_from_world * cam1_from_world.inverse(); }
};

// Downward camera at `altitude_m` over ground z = 0 (planar) or over a volume of height
// `relief_m`, second view moved by `baseline_m` (mostly forward, some sideways and up) and
// rotated by a few degrees.
Scene MakeScene(double altitude_m, double baseline_m, double relief_m, int num_points,
                double noise_px, double outlier_fraction, uint32_t seed) {
  std::mt19937 rng(seed);
  Scene s;
  s.cam1_from_world = test::DownwardCamFromWorld({0, 0, altitude_m}, 0.3);
  s.cam2_from_world =
      test::DownwardCamFromWorld({baseline_m * 0.8, baseline_m * 0.5, altitude_m + 0.3 * baseline_m},
                                 0.3 + 2.0 * kDeg, 1.5 * kDeg, -1.0 * kDeg);
  const double half_x = altitude_m * 0.85, half_y = altitude_m * 0.85;
  if (relief_m > 0) {
    s.points = test::VolumePoints(num_points, {-half_x, -half_y, 0.0}, {half_x, half_y, relief_m},
                                  rng);
  } else {
    s.points = test::PlanePoints(num_points, -half_x, half_x, -half_y, half_y, 0.0, rng);
  }
  s.matches = test::MatchTwoViews(s.camera, s.cam1_from_world, s.cam2_from_world, s.points,
                                  noise_px, outlier_fraction, rng);
  return s;
}

TwoViewOptions SequentialOptions() {
  TwoViewOptions o;
  o.ransac.concurrent = false;
  return o;
}

TEST(Homography, DltExactOnFourPlanarPoints) {
  Scene s = MakeScene(20.0, 1.0, 0.0, 200, 0.0, 0.0, 1);
  ASSERT_GE(s.matches.px1.size(), 20u);
  std::vector<Eigen::Vector2d> a(s.matches.px1.begin(), s.matches.px1.begin() + 4);
  std::vector<Eigen::Vector2d> b(s.matches.px2.begin(), s.matches.px2.begin() + 4);
  const auto h = ComputeHomographyDlt(a, b);
  ASSERT_TRUE(h);
  for (size_t i = 0; i < s.matches.px1.size(); ++i) {
    const Eigen::Vector2d p = (*h * s.matches.px1[i].homogeneous()).hnormalized();
    EXPECT_NEAR((p - s.matches.px2[i]).norm(), 0.0, 1e-6) << i;
  }
}

TEST(Fundamental, EightPointSatisfiesEpipolarConstraint) {
  Scene s = MakeScene(20.0, 3.0, 12.0, 200, 0.0, 0.0, 2);
  ASSERT_GE(s.matches.px1.size(), 50u);
  const auto f = ComputeFundamental8Point(s.matches.px1, s.matches.px2);
  ASSERT_TRUE(f);
  EXPECT_NEAR(f->determinant(), 0.0, 1e-12);
  const std::vector<double> w(s.matches.px1.size(), 1.0);
  const TwoViewScore score = ScoreFundamental(*f, s.matches.px1, s.matches.px2, w, 1e-6, 1e-6);
  EXPECT_EQ(score.num_inliers, static_cast<int>(s.matches.px1.size()));
}

TEST(TwoViewRansac, HomographyInliersOnNoisyPlaneWithOutliers) {
  Scene s = MakeScene(20.0, 0.8, 0.0, 500, 1.0, 0.25, 3);
  const size_t n = s.matches.px1.size();
  ASSERT_GE(n, 200u);
  TwoViewRansacOptions o;
  o.concurrent = false;
  const auto sets = DrawEightPointSets(static_cast<int>(n), o.iterations, 3);
  const auto h = FindHomographyRansac(o, s.matches.px1, s.matches.px2,
                                      std::vector<double>(n, 1.0), sets);
  ASSERT_TRUE(h);
  int true_in = 0, flagged_true = 0, false_pos = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!s.matches.outlier[i]) ++true_in;
    if (h->score.inliers[i] && !s.matches.outlier[i]) ++flagged_true;
    if (h->score.inliers[i] && s.matches.outlier[i]) ++false_pos;
  }
  // With 1 px noise in both images a true match passes both 5.991 transfer tests with p ~ 0.75.
  EXPECT_GT(flagged_true, 0.7 * true_in);
  EXPECT_LT(false_pos, 0.03 * n);
}

TEST(TwoViewRansac, SameSeedSameResultConcurrentOrNot) {
  Scene s = MakeScene(20.0, 0.8, 0.0, 300, 1.0, 0.2, 4);
  const std::vector<double> w(s.matches.px1.size(), 1.0);
  TwoViewRansacOptions seq, conc;
  seq.concurrent = false;
  conc.concurrent = true;
  const auto a = FindHomographyAndFundamental(seq, s.matches.px1, s.matches.px2, w, 77);
  const auto b = FindHomographyAndFundamental(conc, s.matches.px1, s.matches.px2, w, 77);
  ASSERT_TRUE(a.homography && b.homography && a.fundamental && b.fundamental);
  EXPECT_EQ(a.homography->score.score, b.homography->score.score);
  EXPECT_EQ(a.fundamental->score.score, b.fundamental->score.score);
  EXPECT_TRUE(a.homography->matrix.isApprox(b.homography->matrix));
}

// The main use case: flat ground, small baselines (2-5 % of the altitude), 1 px noise, outliers.
class PlanarBaseline : public ::testing::TestWithParam<double> {};

TEST_P(PlanarBaseline, PicksHomographyAndRecoversMotion) {
  const double altitude = 25.0;
  const double baseline = GetParam() * altitude;
  Scene s = MakeScene(altitude, baseline, 0.0, 600, 1.0, 0.25, 10);
  ASSERT_GE(s.matches.px1.size(), 300u);
  TwoViewFailure failure = TwoViewFailure::kNone;
  const auto r = ReconstructTwoView(SequentialOptions(), ToIntrinsics(s.camera), s.matches.px1,
                                    s.matches.px2, {}, 5, &failure);
  ASSERT_TRUE(r) << "failure " << static_cast<int>(failure);
  EXPECT_EQ(r->model, TwoViewModel::kHomography);
  EXPECT_LT(r->gric_homography, r->gric_fundamental);
  const Eigen::Isometry3d truth = s.cam2_from_cam1();
  EXPECT_LT(test::RotationDistanceRad(r->cam2_from_cam1.linear(), truth.linear()), 0.3 * kDeg);
  EXPECT_NEAR(r->cam2_from_cam1.translation().norm(), 1.0, 1e-9);
  EXPECT_LT(AngleBetween(r->cam2_from_cam1.translation(), truth.translation()), 6.0 * kDeg);
  // Structure: triangulated inlier points match the truth up to the scale |t_true|.
  // Depth noise of a 3-5 % baseline with 1 px noise is ~7-12 % of the depth per point.
  const double scale = truth.translation().norm();
  std::vector<double> rel_err;
  for (size_t i = 0; i < s.matches.px1.size(); ++i) {
    if (!r->triangulated[i] || s.matches.outlier[i]) continue;
    const Eigen::Vector3d p_true = s.cam1_from_world * s.points[s.matches.point_indices[i]];
    const Eigen::Vector3d p = r->points_in_cam1[i] * scale;
    rel_err.push_back((p - p_true).norm() / p_true.z());
  }
  ASSERT_GT(rel_err.size(), 200u);
  std::sort(rel_err.begin(), rel_err.end());
  EXPECT_LT(rel_err[rel_err.size() / 2], 0.1);
  int wrongly_triangulated = 0;
  for (size_t i = 0; i < s.matches.px1.size(); ++i) {
    if (r->triangulated[i] && s.matches.outlier[i]) ++wrongly_triangulated;
  }
  EXPECT_LT(wrongly_triangulated, 0.03 * s.matches.px1.size());
}

INSTANTIATE_TEST_SUITE_P(SmallBaselines, PlanarBaseline, ::testing::Values(0.03, 0.04, 0.05));

TEST(ReconstructTwoView, PicksFundamentalOnVolumeAndRecoversMotion) {
  Scene s = MakeScene(20.0, 2.0, 10.0, 1500, 1.0, 0.2, 11);
  ASSERT_GE(s.matches.px1.size(), 300u);
  TwoViewFailure failure = TwoViewFailure::kNone;
  const auto r = ReconstructTwoView(SequentialOptions(), ToIntrinsics(s.camera), s.matches.px1,
                                    s.matches.px2, {}, 6, &failure);
  ASSERT_TRUE(r) << "failure " << static_cast<int>(failure);
  EXPECT_EQ(r->model, TwoViewModel::kFundamental);
  EXPECT_LT(r->ratio_homography, 0.45);
  EXPECT_GT(r->gric_homography, r->gric_fundamental);
  const Eigen::Isometry3d truth = s.cam2_from_cam1();
  EXPECT_LT(test::RotationDistanceRad(r->cam2_from_cam1.linear(), truth.linear()), 0.6 * kDeg);
  EXPECT_LT(AngleBetween(r->cam2_from_cam1.translation(), truth.translation()), 4.0 * kDeg);
  EXPECT_GT(r->num_triangulated, 250);
  EXPECT_GT(r->parallax_deg, 1.0);
}

// ORB-SLAM's ratio rule works in its design regime (keypoint noise below the assumed sigma).
TEST(ReconstructTwoView, RatioRulePicksHomographyOnPlaneAndFundamentalOnVolume) {
  TwoViewOptions o = SequentialOptions();
  o.model_selection = "ratio";
  Scene plane = MakeScene(25.0, 1.0, 0.0, 600, 0.5, 0.25, 15);
  const auto rp = ReconstructTwoView(o, ToIntrinsics(plane.camera), plane.matches.px1,
                                     plane.matches.px2, {}, 7);
  ASSERT_TRUE(rp);
  EXPECT_EQ(rp->model, TwoViewModel::kHomography);
  EXPECT_GT(rp->ratio_homography, 0.45);
  Scene volume = MakeScene(20.0, 2.0, 10.0, 1500, 0.5, 0.25, 16);
  const auto rv = ReconstructTwoView(o, ToIntrinsics(volume.camera), volume.matches.px1,
                                     volume.matches.px2, {}, 8);
  ASSERT_TRUE(rv);
  EXPECT_EQ(rv->model, TwoViewModel::kFundamental);
  EXPECT_LT(rv->ratio_homography, 0.45);
}

TEST(ReconstructTwoView, DecompositionsReturnTrueMotionOnExactData) {
  for (double relief : {0.0, 14.0}) {
    Scene s = MakeScene(20.0, 1.5, relief, 400, 0.0, 0.0, 12);
    const size_t n = s.matches.px1.size();
    const std::vector<bool> all(n, true);
    const std::vector<double> sigma(n, 1.0);
    const Eigen::Isometry3d truth = s.cam2_from_cam1();
    std::optional<TwoViewReconstruction> r;
    if (relief == 0.0) {
      const auto h = ComputeHomographyDlt(s.matches.px1, s.matches.px2);
      ASSERT_TRUE(h);
      r = ReconstructFromHomography(SequentialOptions(), ToIntrinsics(s.camera), *h,
                                    s.matches.px1, s.matches.px2, all, sigma);
    } else {
      const auto f = ComputeFundamental8Point(s.matches.px1, s.matches.px2);
      ASSERT_TRUE(f);
      r = ReconstructFromFundamental(SequentialOptions(), ToIntrinsics(s.camera), *f,
                                     s.matches.px1, s.matches.px2, all, sigma);
    }
    ASSERT_TRUE(r) << "relief " << relief;
    EXPECT_LT(test::RotationDistanceRad(r->cam2_from_cam1.linear(), truth.linear()), 1e-6);
    EXPECT_LT(AngleBetween(r->cam2_from_cam1.translation(), truth.translation()), 1e-6);
    EXPECT_EQ(r->num_triangulated, static_cast<int>(n));
  }
}

TEST(ReconstructTwoView, PureRotationIsRejected) {
  std::mt19937 rng(13);
  test::SyntheticCamera cam;
  const auto points = test::PlanePoints(500, -17, 17, -17, 17, 0.0, rng);
  const auto c1 = test::DownwardCamFromWorld({0, 0, 20}, 0.0);
  const auto c2 = test::DownwardCamFromWorld({0, 0, 20}, 3.0 * kDeg, 2.0 * kDeg);
  const auto m = test::MatchTwoViews(cam, c1, c2, points, 1.0, 0.1, rng);
  TwoViewFailure failure = TwoViewFailure::kNone;
  const auto r =
      ReconstructTwoView(SequentialOptions(), ToIntrinsics(cam), m.px1, m.px2, {}, 1, &failure);
  EXPECT_FALSE(r);
  EXPECT_NE(failure, TwoViewFailure::kNone);
}

TEST(ReconstructTwoView, DegenerateInputsGiveNullopt) {
  const PinholeIntrinsics k{400, 400, 320, 240};
  const TwoViewOptions o = SequentialOptions();
  TwoViewFailure failure = TwoViewFailure::kNone;
  // Too few matches.
  std::vector<Eigen::Vector2d> a(7, Eigen::Vector2d(1, 2)), b(7, Eigen::Vector2d(3, 4));
  EXPECT_FALSE(ReconstructTwoView(o, k, a, b, {}, 1, &failure));
  EXPECT_EQ(failure, TwoViewFailure::kBadInput);
  // Size mismatch.
  a.assign(100, Eigen::Vector2d(1, 2));
  b.assign(99, Eigen::Vector2d(1, 2));
  EXPECT_FALSE(ReconstructTwoView(o, k, a, b, {}, 1, &failure));
  EXPECT_EQ(failure, TwoViewFailure::kBadInput);
  // All points identical.
  b.assign(100, Eigen::Vector2d(5, 6));
  EXPECT_FALSE(ReconstructTwoView(o, k, a, b, {}, 1, &failure));
  EXPECT_FALSE(ComputeHomographyDlt(a, b));
  EXPECT_FALSE(ComputeFundamental8Point(a, b));
  // NaN.
  Scene s = MakeScene(20.0, 1.0, 0.0, 300, 1.0, 0.0, 14);
  auto px2 = s.matches.px2;
  px2[3].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(ReconstructTwoView(o, k, s.matches.px1, px2, {}, 1, &failure));
  EXPECT_EQ(failure, TwoViewFailure::kBadInput);
  // Bad sigma and bad intrinsics.
  EXPECT_FALSE(ReconstructTwoView(o, k, s.matches.px1, s.matches.px2,
                                  std::vector<double>(s.matches.px1.size(), 0.0), 1, &failure));
  EXPECT_FALSE(ReconstructTwoView(o, PinholeIntrinsics{0, 0, 0, 0}, s.matches.px1,
                                  s.matches.px2, {}, 1, &failure));
  // No motion at all (identical images): nothing to triangulate.
  EXPECT_FALSE(ReconstructTwoView(o, k, s.matches.px1, s.matches.px1, {}, 1, &failure));
  // Collinear points for the DLT.
  std::vector<Eigen::Vector2d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(10.0 * i, 5.0 * i);
  EXPECT_FALSE(ComputeHomographyDlt(line, line));
}

}  // namespace
}  // namespace evp::slam
