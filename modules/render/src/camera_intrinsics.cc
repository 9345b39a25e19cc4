#include "evp/render/camera_intrinsics.h"

#include <cmath>

#include "evp/common/options.h"

namespace evp::render {

void CameraIntrinsics::Check() const {
  EVP_CONFIG_CHECK(width > 0 && height > 0, "camera width and height must be > 0 px");
  EVP_CONFIG_CHECK(width <= 16384 && height <= 16384,
                   "camera width and height must be <= 16384 px");
  EVP_CONFIG_CHECK(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0,
                   "camera fx and fy must be finite and > 0 px");
  EVP_CONFIG_CHECK(
      std::isfinite(cx) && std::isfinite(cy) && cx >= 0 && cy >= 0 && cx < width && cy < height,
      "camera principal point (cx, cy) must lie inside the image");
  EVP_CONFIG_CHECK(std::isfinite(k1) && std::isfinite(k2) && std::isfinite(p1) &&
                       std::isfinite(p2) && std::isfinite(k3),
                   "camera distortion coefficients must be finite");
}

bool CameraIntrinsics::HasDistortion() const {
  return k1 != 0.0 || k2 != 0.0 || p1 != 0.0 || p2 != 0.0 || k3 != 0.0;
}

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& u) const {
  const double x = u.x(), y = u.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

bool CameraIntrinsics::Project(const Eigen::Vector3d& p, Eigen::Vector2d* px) const {
  if (!(p.z() > 0.0)) return false;
  const Eigen::Vector2d d = Distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  *px = Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
  return true;
}

}  // namespace evp::render
