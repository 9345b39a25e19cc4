#include "support/synthetic_scene.h"

#include <cmath>

namespace evp::test {

std::vector<Eigen::Vector3d> PlanePoints(int n, double x_min, double x_max, double y_min,
                                         double y_max, double z_m, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(x_min, x_max), uy(y_min, y_max);
  std::vector<Eigen::Vector3d> points;
  points.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double x = ux(rng);
    const double y = uy(rng);
    points.emplace_back(x, y, z_m);
  }
  return points;
}

std::vector<Eigen::Vector3d> VolumePoints(int n, const Eigen::Vector3d& min,
                                          const Eigen::Vector3d& max, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  points.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double a = u(rng), b = u(rng), c = u(rng);
    points.emplace_back(min.x() + a * (max.x() - min.x()), min.y() + b * (max.y() - min.y()),
                        min.z() + c * (max.z() - min.z()));
  }
  return points;
}

Eigen::Matrix3d BodyFromCameraRotation() {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(-1, 0, 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  return r;
}

Eigen::Isometry3d DownwardCamFromWorld(const Eigen::Vector3d& body_in_world, double yaw_rad,
                                       double roll_rad, double pitch_rad) {
  const Eigen::Matrix3d world_from_body =
      (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.linear() = world_from_body * BodyFromCameraRotation();
  world_from_cam.translation() = body_in_world;
  return world_from_cam.inverse();
}

std::vector<Eigen::Isometry3d> CircleTrajectory(const Eigen::Vector2d& center_m, double radius_m,
                                                double altitude_m, double arc_rad, int n) {
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const double a = n > 1 ? arc_rad * i / (n - 1) : 0.0;
    const Eigen::Vector3d p(center_m.x() + radius_m * std::cos(a),
                            center_m.y() + radius_m * std::sin(a), altitude_m);
    poses.push_back(DownwardCamFromWorld(p, a + M_PI / 2));
  }
  return poses;
}

std::vector<Eigen::Isometry3d> LineTrajectory(const Eigen::Vector2d& start_m,
                                              const Eigen::Vector2d& end_m, double altitude_m,
                                              int n) {
  const Eigen::Vector2d d = end_m - start_m;
  const double yaw = std::atan2(d.y(), d.x());
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    const double s = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
    const Eigen::Vector2d p = start_m + s * d;
    poses.push_back(DownwardCamFromWorld(Eigen::Vector3d(p.x(), p.y(), altitude_m), yaw));
  }
  return poses;
}

std::vector<Eigen::Isometry3d> LawnmowerTrajectory(const Eigen::Vector2d& origin_m,
                                                   double leg_length_m, double spacing_m,
                                                   int legs, int poses_per_leg,
                                                   double altitude_m) {
  std::vector<Eigen::Isometry3d> poses;
  for (int leg = 0; leg < legs; ++leg) {
    const double y = origin_m.y() + leg * spacing_m;
    Eigen::Vector2d a(origin_m.x(), y), b(origin_m.x() + leg_length_m, y);
    if (leg % 2 == 1) std::swap(a, b);
    const auto line = LineTrajectory(a, b, altitude_m, poses_per_leg);
    poses.insert(poses.end(), line.begin(), line.end());
  }
  return poses;
}

namespace {
Eigen::Vector2d RandomPixel(const SyntheticCamera& camera, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(0.0, camera.width), uy(0.0, camera.height);
  const double x = ux(rng);
  const double y = uy(rng);
  return {x, y};
}
}  // namespace

std::vector<SyntheticObservation> ProjectPoints(const SyntheticCamera& camera,
                                                const Eigen::Isometry3d& cam_from_world,
                                                const std::vector<Eigen::Vector3d>& points,
                                                double noise_px, double outlier_fraction,
                                                std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<SyntheticObservation> out;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    const Eigen::Vector3d p = cam_from_world * points[i];
    if (p.z() < 0.1) continue;
    const Eigen::Vector2d px = camera.Project(p);
    if (!camera.InImage(px)) continue;
    SyntheticObservation o;
    o.point_index = i;
    const double nx = noise(rng);
    const double ny = noise(rng);
    o.pixel_px = noise_px > 0 ? Eigen::Vector2d(px.x() + nx, px.y() + ny) : px;
    if (u(rng) < outlier_fraction) {
      o.outlier = true;
      o.pixel_px = RandomPixel(camera, rng);
    }
    out.push_back(o);
  }
  return out;
}

TwoViewMatches MatchTwoViews(const SyntheticCamera& camera, const Eigen::Isometry3d& cam1_from_world,
                             const Eigen::Isometry3d& cam2_from_world,
                             const std::vector<Eigen::Vector3d>& points, double noise_px,
                             double outlier_fraction, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  TwoViewMatches m;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    const Eigen::Vector3d p1 = cam1_from_world * points[i];
    const Eigen::Vector3d p2 = cam2_from_world * points[i];
    if (p1.z() < 0.1 || p2.z() < 0.1) continue;
    Eigen::Vector2d a = camera.Project(p1), b = camera.Project(p2);
    if (!camera.InImage(a) || !camera.InImage(b)) continue;
    if (noise_px > 0) {
      const double n1 = noise(rng), n2 = noise(rng), n3 = noise(rng), n4 = noise(rng);
      a += Eigen::Vector2d(n1, n2);
      b += Eigen::Vector2d(n3, n4);
    }
    bool outlier = false;
    if (u(rng) < outlier_fraction) {
      outlier = true;
      b = RandomPixel(camera, rng);
    }
    m.px1.push_back(a);
    m.px2.push_back(b);
    m.point_indices.push_back(i);
    m.outlier.push_back(outlier);
  }
  return m;
}

}  // namespace evp::test
