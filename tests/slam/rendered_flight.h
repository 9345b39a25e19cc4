#pragma once
// A downward camera flying over procedurally textured flat ground, rendered with evp_render:
// images, ground-truth poses and telemetry (range, baro, attitude) for the system tests.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "evp/render/flight_path.h"
#include "evp/render/ground_texture.h"
#include "evp/render/renderer.h"
#include "evp/slam/system/slam_options.h"
#include "evp/slam/system/world_alignment.h"

namespace evp::test {

struct RenderedFlight {
  std::vector<cv::Mat> images;
  std::vector<int64_t> utime_us;
  std::vector<Eigen::Isometry3d> world_from_camera;  // truth, ENU
  std::vector<Eigen::Isometry3d> world_from_body;
  render::CameraIntrinsics camera;

  // `frames` images at 10 Hz (times from 1 s) of the downward camera on a body whose pose at
  // t seconds is world_from_body_at(t).
  static RenderedFlight Render(const render::GroundOptions& ground_options,
                               const render::RenderOptions& render_options, int frames,
                               const std::function<Eigen::Isometry3d(double)>& world_from_body_at) {
    RenderedFlight f;
    f.camera = render_options.camera;
    render::Renderer renderer(render::GroundTexture::Load(ground_options), render_options);
    const Eigen::Isometry3d body_from_camera = render::DownwardBodyFromCamera();
    for (int i = 0; i < frames; ++i) {
      const Eigen::Isometry3d wb = world_from_body_at(0.1 * i);
      const Eigen::Isometry3d wc = wb * body_from_camera;
      render::RenderRequest req;
      req.world_from_camera = wc;
      req.frame_index = static_cast<uint64_t>(i);
      f.images.push_back(renderer.Render(req));
      f.utime_us.push_back(1000000 + 100000 * static_cast<int64_t>(i));
      f.world_from_camera.push_back(wc);
      f.world_from_body.push_back(wb);
    }
    return f;
  }

  // Frames 10 Hz, body at `altitude_m` moving along a gentle S-curve at `speed_m_s`, with a
  // small roll/pitch wobble.
  static RenderedFlight Make(int frames, double altitude_m = 12.0, double speed_m_s = 1.5,
                             uint64_t seed = 3) {
    render::GroundOptions g;
    g.metres_per_px = 0.02;
    g.procedural.size_px = 3072;
    g.procedural.seed = seed;
    g.border = "reflect";
    render::RenderOptions ro;
    ro.camera = render::CameraIntrinsics();  // 640 x 380, fx 420
    ro.noise_sigma = 1.0;
    ro.motion_blur = false;
    ro.seed = seed;
    return Render(g, ro, frames, [&](double t) {
      const double x = -10.0 + speed_m_s * t;
      const double y = 1.5 * std::sin(0.15 * t);
      const double yaw = std::atan2(1.5 * 0.15 * std::cos(0.15 * t), speed_m_s) + 0.2;
      const double roll = 0.02 * std::sin(1.3 * t), pitch = 0.02 * std::cos(0.9 * t);
      Eigen::Isometry3d wb = Eigen::Isometry3d::Identity();
      wb.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
      wb.translation() = Eigen::Vector3d(x, y, altitude_m + 0.05 * std::sin(0.7 * t));
      return wb;
    });
  }

  // Telemetry at the image times (range along body -z to the ground z = 0).
  slam::Telemetry TelemetryAt(int i) const {
    slam::Telemetry t;
    t.utime_us = utime_us[i];
    const Eigen::Vector3d down = world_from_body[i].linear() * Eigen::Vector3d(0, 0, -1);
    t.range_m = world_from_body[i].translation().z() / -down.z();
    t.baro_altitude_m = world_from_body[i].translation().z();
    t.attitude_valid = true;
    t.world_from_body = Eigen::Quaterniond(world_from_body[i].linear());
    return t;
  }

  // SLAM options for this camera.
  slam::SlamOptions Options() const {
    slam::SlamOptions o;
    o.camera.width = camera.width;
    o.camera.height = camera.height;
    o.camera.fx = camera.fx;
    o.camera.fy = camera.fy;
    o.camera.cx = camera.cx;
    o.camera.cy = camera.cy;
    o.camera.fps = 10;
    o.orb.num_features = 1000;
    return o;
  }
};

}  // namespace evp::test
