#include "evp/slam/camera/pinhole_radtan.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace evp::slam {
namespace {

// Border samples per image side used to find the undistorted bounds (ORB-SLAM uses only the
// four corners; sampling the sides also covers pincushion distortion).
constexpr int kBoundSamplesPerSide = 32;

// d(distorted normalised)/d(normalised) at (x, y).
Eigen::Matrix2d DistortJacobian(const RadTanDistortion& d, double x, double y) {
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double dradial = d.k1 + r2 * (2.0 * d.k2 + 3.0 * d.k3 * r2);  // d radial / d r2
  const double cross = 2.0 * x * y * dradial + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  Eigen::Matrix2d j;
  j(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
  j(0, 1) = cross;
  j(1, 0) = cross;
  j(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  return j;
}

}  // namespace

PinholeRadtan::PinholeRadtan(int width, int height, const PinholeIntrinsics& pinhole,
                             const RadTanDistortion& distortion)
    : width_(width), height_(height), pinhole_(pinhole), distortion_(distortion) {
  if (width <= 0 || height <= 0 || !(pinhole.fx > 0.0) || !(pinhole.fy > 0.0)) std::abort();
  bounds_ = ComputeUndistortedBounds();
}

Eigen::Vector2d PinholeRadtan::Distort(const Eigen::Vector2d& n) const {
  const RadTanDistortion& d = distortion_;
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double xy2 = 2.0 * x * y;
  return {x * radial + d.p1 * xy2 + d.p2 * (r2 + 2.0 * x * x),
          y * radial + d.p1 * (r2 + 2.0 * y * y) + d.p2 * xy2};
}

Eigen::Vector2d PinholeRadtan::Undistort(const Eigen::Vector2d& distorted) const {
  if (distortion_.IsZero()) return distorted;
  // Gauss-Newton on Distort(n) = distorted, starting from the distorted point.
  Eigen::Vector2d n = distorted;
  for (int it = 0; it < kUndistortIterations; ++it) {
    const Eigen::Vector2d residual = Distort(n) - distorted;
    if (residual.squaredNorm() < kUndistortTolerance * kUndistortTolerance) break;
    const Eigen::Matrix2d j = DistortJacobian(distortion_, n.x(), n.y());
    const double det = j.determinant();
    if (std::abs(det) < std::numeric_limits<double>::epsilon()) break;
    n -= j.inverse() * residual;
  }
  return n;
}

bool PinholeRadtan::Project(const Eigen::Vector3d& point_in_cam, Eigen::Vector2d* pixel) const {
  return ProjectWithJacobian(point_in_cam, pixel, nullptr);
}

bool PinholeRadtan::ProjectWithJacobian(const Eigen::Vector3d& p, Eigen::Vector2d* pixel,
                                        Eigen::Matrix<double, 2, 3>* jacobian) const {
  if (!(p.z() > 0.0)) return false;
  const double inv_z = 1.0 / p.z();
  const Eigen::Vector2d n(p.x() * inv_z, p.y() * inv_z);
  const Eigen::Vector2d d = Distort(n);
  if (pixel) *pixel = {pinhole_.fx * d.x() + pinhole_.cx, pinhole_.fy * d.y() + pinhole_.cy};
  if (jacobian) {
    Eigen::Matrix<double, 2, 3> dn_dp;
    dn_dp << inv_z, 0.0, -n.x() * inv_z, 0.0, inv_z, -n.y() * inv_z;
    Eigen::Matrix2d f = Eigen::Matrix2d::Zero();
    f(0, 0) = pinhole_.fx;
    f(1, 1) = pinhole_.fy;
    *jacobian = f * DistortJacobian(distortion_, n.x(), n.y()) * dn_dp;
  }
  return true;
}

Eigen::Vector3d PinholeRadtan::Unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d d((pixel.x() - pinhole_.cx) / pinhole_.fx,
                          (pixel.y() - pinhole_.cy) / pinhole_.fy);
  const Eigen::Vector2d n = Undistort(d);
  return {n.x(), n.y(), 1.0};
}

void PinholeRadtan::UndistortPoints(const std::vector<cv::Point2f>& distorted,
                                    std::vector<cv::Point2f>* undistorted) const {
  if (undistorted != &distorted) *undistorted = distorted;
  if (distortion_.IsZero()) return;
  for (cv::Point2f& pt : *undistorted) {
    const Eigen::Vector3d ray = Unproject(Eigen::Vector2d(pt.x, pt.y));
    pt.x = static_cast<float>(pinhole_.fx * ray.x() + pinhole_.cx);
    pt.y = static_cast<float>(pinhole_.fy * ray.y() + pinhole_.cy);
  }
}

ImageBounds PinholeRadtan::ComputeUndistortedBounds() const {
  ImageBounds b;
  if (distortion_.IsZero()) {
    b.max_x = width_;
    b.max_y = height_;
    return b;
  }
  b.min_x = b.min_y = std::numeric_limits<double>::max();
  b.max_x = b.max_y = std::numeric_limits<double>::lowest();
  auto add = [&](double u, double v) {
    const Eigen::Vector3d ray = Unproject(Eigen::Vector2d(u, v));
    const double x = pinhole_.fx * ray.x() + pinhole_.cx;
    const double y = pinhole_.fy * ray.y() + pinhole_.cy;
    b.min_x = std::min(b.min_x, x);
    b.max_x = std::max(b.max_x, x);
    b.min_y = std::min(b.min_y, y);
    b.max_y = std::max(b.max_y, y);
  };
  for (int i = 0; i <= kBoundSamplesPerSide; ++i) {
    const double s = static_cast<double>(i) / kBoundSamplesPerSide;
    add(s * width_, 0.0);
    add(s * width_, height_);
    add(0.0, s * height_);
    add(width_, s * height_);
  }
  return b;
}

}  // namespace evp::slam
