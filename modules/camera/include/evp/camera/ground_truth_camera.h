#pragma once
/// The simulated downward camera: renders the ground from the simulator's true camera pose.
///
/// The simulator's poses reach a PoseFeed (evp-camera pushes every GROUND_TRUTH message into
/// it); GroundTruthCamera renders one image per 1/fps of simulation time, at the pose interpolated for
/// the middle of the exposure, with motion blur over the exposure, a slowly drifting exposure
/// gain and sensor noise (render::RenderOptions). The image time is the capture time in the
/// simulator's clock, so images and ground truth share one time base. When the consumer falls
/// behind, GroundTruthCamera skips to the newest capture time instead of delivering stale images.

#include <Eigen/Geometry>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <random>

#include "evp/camera/image_source.h"
#include "evp/common/options.h"
#include "evp/render/ground_texture.h"
#include "evp/render/renderer.h"

namespace evp::camera {

/// True camera poses over time, from any thread; read by GroundTruthCamera. Thread-safe.
class PoseFeed {
 public:
  explicit PoseFeed(std::size_t history = 256) : history_(history) {}

  /// Adds the pose world_from_camera at time `utime` (microseconds). A time not after the newest
  /// is ignored (returns false).
  bool Push(int64_t utime, const Eigen::Isometry3d& world_from_camera);
  /// Wakes every waiter; later waits return false at once.
  void Close();
  /// Waits until the newest sample is at or after `utime`. False if closed or timed out.
  bool WaitFor(int64_t utime, std::chrono::milliseconds timeout) const;
  /// Waits for the first sample; false if closed or timed out.
  bool WaitAny(std::chrono::milliseconds timeout) const;
  /// The pose at `utime`, interpolated between the two samples around it (clamped to the
  /// oldest/newest kept); nullopt if there is no sample.
  std::optional<Eigen::Isometry3d> At(int64_t utime) const;
  bool closed() const;
  /// Time of the newest sample; INT64_MIN if none.
  int64_t newest() const;

 private:
  struct Sample {
    int64_t utime;
    Eigen::Isometry3d pose;
  };
  std::size_t history_;
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::deque<Sample> samples_;
  bool closed_ = false;
};

/// The simulated camera's options.
struct GroundTruthCameraOptions {
  render::GroundOptions ground;   ///< the ground imagery and its size in metres
  render::RenderOptions render;   ///< intrinsics, image size (default 640x380), noise, blur
  double fps = 30.0;              ///< images per second of simulation time, Hz
  double exposure_s = 0.006;      ///< exposure time (motion blur), s
  double gain_walk_sigma = 0.005; ///< exposure drift: relative gain change per image (1 sigma)
  double gain_min = 0.75;         ///< exposure gain bounds
  double gain_max = 1.25;
  double wait_timeout_s = 1.0;    ///< how long Next() waits for the simulator before kSkip, s

  template <class V>
  void Fields(V& v) {
    v("ground", ground, "");
    v("render", render, "");
    v("fps", fps, "Hz");
    v("exposure_s", exposure_s, "s");
    v("gain_walk_sigma", gain_walk_sigma, "relative");
    v("gain_min", gain_min, "");
    v("gain_max", gain_max, "");
    v("wait_timeout_s", wait_timeout_s, "s");
  }
  void Check() const;
};

/// See the file comment. Next() blocks until the simulator has reached the next capture time
/// (or the feed is closed: kEnd; or nothing arrives for wait_timeout_s: kSkip, "no ground truth").
class GroundTruthCamera : public ImageSource {
 public:
  /// Loads the ground (throws ConfigError on bad options).
  GroundTruthCamera(const GroundTruthCameraOptions& options, std::shared_ptr<PoseFeed> feed);
  SourceStatus Next(SourceFrame* frame, std::string* error) override;
  std::string Describe() const override;
  double NominalFps() const override { return options_.fps; }

 private:
  GroundTruthCameraOptions options_;
  std::shared_ptr<PoseFeed> feed_;
  std::unique_ptr<render::Renderer> renderer_;
  int64_t period_us_;
  int64_t half_exposure_us_;
  std::optional<int64_t> next_capture_us_;
  int64_t index_ = 0;
  double gain_ = 1.0;
  std::mt19937_64 rng_;
};

}  // namespace evp::camera
