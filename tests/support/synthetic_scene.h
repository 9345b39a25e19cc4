#pragma once
/// Synthetic scenes for geometry tests: landmarks on the ground plane or in a volume, drone
/// trajectories with a downward camera (mounted as docs/architecture.md says), projections to
/// pixels with Gaussian noise and outliers. Deterministic given the caller's std::mt19937.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <random>
#include <vector>

namespace evp::test {

/// A pinhole camera (undistorted pixels) with its image size.
struct SyntheticCamera {
  double fx = 400.0, fy = 400.0, cx = 320.0, cy = 240.0;  ///< px
  int width = 640, height = 480;                          ///< px
  /// Pixel of a camera-frame point (z > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& p_cam) const {
    return {fx * p_cam.x() / p_cam.z() + cx, fy * p_cam.y() / p_cam.z() + cy};
  }
  bool InImage(const Eigen::Vector2d& px) const {
    return px.x() >= 0 && px.y() >= 0 && px.x() < width && px.y() < height;
  }
};

/// `n` points uniform on the ground plane z = `z_m` over [x_min, x_max] x [y_min, y_max] (world).
std::vector<Eigen::Vector3d> PlanePoints(int n, double x_min, double x_max, double y_min,
                                         double y_max, double z_m, std::mt19937& rng);

/// `n` points uniform in the box [min, max] (world).
std::vector<Eigen::Vector3d> VolumePoints(int n, const Eigen::Vector3d& min,
                                          const Eigen::Vector3d& max, std::mt19937& rng);

/// body_from_camera of the downward camera: camera x = body -y, camera y = body -x,
/// camera z = body -z (image top towards the body's forward axis).
Eigen::Matrix3d BodyFromCameraRotation();

/// cam_from_world of a downward camera whose body (FLU) is at `body_in_world` (ENU) with yaw
/// `yaw_rad` (about world z, 0 = body x along world x) and small `roll_rad`, `pitch_rad`.
Eigen::Isometry3d DownwardCamFromWorld(const Eigen::Vector3d& body_in_world, double yaw_rad,
                                       double roll_rad = 0.0, double pitch_rad = 0.0);

/// `n` cam_from_world poses on a circle of `radius_m` around (cx, cy) at `altitude_m`, the body
/// facing along the direction of travel, over `arc_rad` of the circle.
std::vector<Eigen::Isometry3d> CircleTrajectory(const Eigen::Vector2d& center_m, double radius_m,
                                                double altitude_m, double arc_rad, int n);

/// `n` cam_from_world poses on the segment from `start_m` to `end_m` (x, y) at `altitude_m`,
/// facing along the segment.
std::vector<Eigen::Isometry3d> LineTrajectory(const Eigen::Vector2d& start_m,
                                              const Eigen::Vector2d& end_m, double altitude_m,
                                              int n);

/// A lawnmower survey: `legs` parallel legs along x of length `leg_length_m`, `spacing_m` apart in
/// y, `poses_per_leg` poses each, at `altitude_m`, starting at `origin_m`.
std::vector<Eigen::Isometry3d> LawnmowerTrajectory(const Eigen::Vector2d& origin_m,
                                                   double leg_length_m, double spacing_m,
                                                   int legs, int poses_per_leg,
                                                   double altitude_m);

/// An observation of a landmark in one image.
struct SyntheticObservation {
  int point_index = -1;
  Eigen::Vector2d pixel_px = Eigen::Vector2d::Zero();  ///< noisy (or outlier) pixel
  bool outlier = false;                                ///< replaced by a random pixel
};

/// Projects the visible `points` (z > 0.1, inside the image) into the camera, adds N(0,
/// noise_px^2) per coordinate, and replaces a fraction `outlier_fraction` by uniform pixels.
std::vector<SyntheticObservation> ProjectPoints(const SyntheticCamera& camera,
                                                const Eigen::Isometry3d& cam_from_world,
                                                const std::vector<Eigen::Vector3d>& points,
                                                double noise_px, double outlier_fraction,
                                                std::mt19937& rng);

/// Matches between two views of `points`: those visible in both, each pixel noisy, a fraction
/// `outlier_fraction` of matches with px2 replaced by a uniform pixel.
struct TwoViewMatches {
  std::vector<Eigen::Vector2d> px1, px2;
  std::vector<int> point_indices;
  std::vector<bool> outlier;
};
TwoViewMatches MatchTwoViews(const SyntheticCamera& camera, const Eigen::Isometry3d& cam1_from_world,
                             const Eigen::Isometry3d& cam2_from_world,
                             const std::vector<Eigen::Vector3d>& points, double noise_px,
                             double outlier_fraction, std::mt19937& rng);

}  // namespace evp::test
