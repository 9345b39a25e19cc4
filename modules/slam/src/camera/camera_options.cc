#include "evp/slam/camera/camera_options.h"

#include <cmath>

#include "evp/slam/camera/pinhole_radtan.h"

namespace evp::slam {
namespace {

// Largest accepted image side, px (sanity bound on user input).
constexpr int kMaxImageSide = 20000;
// A distorted corner must map back onto itself within this many pixels after undistortion
// (else the distortion polynomial is not invertible over the image).
constexpr double kCornerRoundTripPx = 0.05;

}  // namespace

void CameraOptions::Check() const {
  EVP_CONFIG_CHECK(width > 0 && width <= kMaxImageSide, "camera width must be in 1..20000 px");
  EVP_CONFIG_CHECK(height > 0 && height <= kMaxImageSide, "camera height must be in 1..20000 px");
  EVP_CONFIG_CHECK(std::isfinite(fx) && fx > 0.0, "camera fx must be > 0");
  EVP_CONFIG_CHECK(std::isfinite(fy) && fy > 0.0, "camera fy must be > 0");
  EVP_CONFIG_CHECK(std::isfinite(cx) && std::isfinite(cy), "camera cx, cy must be finite");
  EVP_CONFIG_CHECK(std::isfinite(k1) && std::isfinite(k2) && std::isfinite(k3) &&
                       std::isfinite(p1) && std::isfinite(p2),
                   "camera distortion coefficients must be finite");
  EVP_CONFIG_CHECK(std::isfinite(fps) && fps > 0.0, "camera fps must be > 0");
  EVP_CONFIG_CHECK(colour == "gray" || colour == "bgr" || colour == "rgb",
                   "camera colour must be gray, bgr or rgb (got '" + colour + "')");
  const PinholeRadtan model(width, height, {fx, fy, cx, cy}, {k1, k2, p1, p2, k3});
  const double corners[4][2] = {
      {0.0, 0.0}, {1.0 * width, 0.0}, {0.0, 1.0 * height}, {1.0 * width, 1.0 * height}};
  for (const auto& c : corners) {
    const Eigen::Vector3d ray = model.Unproject(Eigen::Vector2d(c[0], c[1]));
    Eigen::Vector2d back;
    const bool ok = model.Project(ray, &back) &&
                    (back - Eigen::Vector2d(c[0], c[1])).norm() < kCornerRoundTripPx;
    EVP_CONFIG_CHECK(ok, "camera distortion is not invertible over the image (corner " +
                             std::to_string(c[0]) + ", " + std::to_string(c[1]) + ")");
  }
}

std::unique_ptr<CameraModel> MakeCamera(const CameraOptions& options) {
  options.Check();
  return std::make_unique<PinholeRadtan>(
      options.width, options.height,
      PinholeIntrinsics{options.fx, options.fy, options.cx, options.cy},
      RadTanDistortion{options.k1, options.k2, options.p1, options.p2, options.k3});
}

}  // namespace evp::slam
