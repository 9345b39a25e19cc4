#pragma once
// Helpers for the renderer tests: camera poses with EVP's downward mounting, dotted textures.

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace evp::render::testing {

// body_from_camera of the downward camera (docs/architecture.md): camera x = body -y,
// camera y = body -x, camera z = body -z.
inline Eigen::Matrix3d BodyFromCamera() {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(-1, 0, 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  return r;
}

// world_from_camera of a body at `position` with yaw (about z, from east), pitch, roll (deg).
inline Eigen::Isometry3d DownCamera(const Eigen::Vector3d& position, double yaw_deg,
                                    double pitch_deg = 0.0, double roll_deg = 0.0) {
  const double d = M_PI / 180.0;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix() *
               BodyFromCamera();
  t.translation() = position;
  return t;
}

// A black texture with Gaussian white dots every `step` px (sigma in px); dot centres in `dots`.
inline cv::Mat DotTexture(int w, int h, int step, double sigma, std::vector<cv::Point2d>* dots) {
  cv::Mat f = cv::Mat::zeros(h, w, CV_32F);
  const int r = int(std::ceil(4 * sigma));
  for (int cy = step / 2; cy < h; cy += step)
    for (int cx = step / 2; cx < w; cx += step) {
      dots->emplace_back(cx, cy);
      for (int y = std::max(0, cy - r); y <= std::min(h - 1, cy + r); ++y)
        for (int x = std::max(0, cx - r); x <= std::min(w - 1, cx + r); ++x)
          f.at<float>(y, x) += float(
              250.0 * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * sigma * sigma)));
    }
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

// Intensity-weighted centroid of `img` in a (2r+1)^2 window at `at`; false if the window leaves
// the image or holds no signal.
inline bool Centroid(const cv::Mat& img, const Eigen::Vector2d& at, int r, Eigen::Vector2d* c) {
  const int x0 = int(std::lround(at.x())), y0 = int(std::lround(at.y()));
  if (x0 - r < 0 || y0 - r < 0 || x0 + r >= img.cols || y0 + r >= img.rows) return false;
  double sw = 0, sx = 0, sy = 0;
  for (int y = y0 - r; y <= y0 + r; ++y)
    for (int x = x0 - r; x <= x0 + r; ++x) {
      const double w = img.at<uint8_t>(y, x);
      sw += w;
      sx += w * x;
      sy += w * y;
    }
  if (sw < 100) return false;
  *c = Eigen::Vector2d(sx / sw, sy / sw);
  return true;
}

}  // namespace evp::render::testing
