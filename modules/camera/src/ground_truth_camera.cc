#include "evp/camera/ground_truth_camera.h"

#include <algorithm>
#include <cmath>

namespace evp::camera {

bool PoseFeed::Push(int64_t utime, const Eigen::Isometry3d& world_from_camera) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_ || (!samples_.empty() && utime <= samples_.back().utime)) return false;
    samples_.push_back({utime, world_from_camera});
    while (samples_.size() > history_) samples_.pop_front();
  }
  cv_.notify_all();
  return true;
}

void PoseFeed::Close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  cv_.notify_all();
}

bool PoseFeed::WaitFor(int64_t utime, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, timeout,
               [&] { return closed_ || (!samples_.empty() && samples_.back().utime >= utime); });
  return !closed_ && !samples_.empty() && samples_.back().utime >= utime;
}

bool PoseFeed::WaitAny(std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return closed_ || !samples_.empty(); });
  return !closed_ && !samples_.empty();
}

std::optional<Eigen::Isometry3d> PoseFeed::At(int64_t utime) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (samples_.empty()) return std::nullopt;
  if (utime <= samples_.front().utime) return samples_.front().pose;
  if (utime >= samples_.back().utime) return samples_.back().pose;
  auto after = samples_.begin();
  while (after->utime < utime) ++after;
  const auto before = std::prev(after);
  const double a = static_cast<double>(utime - before->utime) /
                   static_cast<double>(after->utime - before->utime);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = (1.0 - a) * before->pose.translation() + a * after->pose.translation();
  const Eigen::Quaterniond q0(before->pose.rotation()), q1(after->pose.rotation());
  out.linear() = q0.slerp(a, q1).normalized().toRotationMatrix();
  return out;
}

bool PoseFeed::closed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return closed_;
}

int64_t PoseFeed::newest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return samples_.empty() ? INT64_MIN : samples_.back().utime;
}

void GroundTruthCameraOptions::Check() const {
  ground.Check();
  render.Check();
  EVP_CONFIG_CHECK(fps > 0 && fps <= 1000, "sim.fps must be in (0, 1000]");
  EVP_CONFIG_CHECK(exposure_s >= 0 && exposure_s < 1.0 / fps, "sim.exposure_s must be in [0, 1/fps)");
  EVP_CONFIG_CHECK(gain_walk_sigma >= 0, "sim.gain_walk_sigma must be >= 0");
  EVP_CONFIG_CHECK(gain_min > 0 && gain_min <= 1 && gain_max >= 1, "sim gain bounds must bracket 1");
  EVP_CONFIG_CHECK(wait_timeout_s > 0, "sim.wait_timeout_s must be > 0");
}

GroundTruthCamera::GroundTruthCamera(const GroundTruthCameraOptions& options, std::shared_ptr<PoseFeed> feed)
    : options_(options),
      feed_(std::move(feed)),
      period_us_(static_cast<int64_t>(std::llround(1e6 / options.fps))),
      half_exposure_us_(static_cast<int64_t>(std::llround(0.5e6 * options.exposure_s))),
      rng_(options.render.seed) {
  options_.Check();
  renderer_ = std::make_unique<render::Renderer>(render::GroundTexture::Load(options_.ground),
                                                 options_.render);
}

SourceStatus GroundTruthCamera::Next(SourceFrame* frame, std::string* error) {
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(options_.wait_timeout_s * 1e3));
  if (!next_capture_us_) {
    if (!feed_->WaitAny(timeout)) {
      if (feed_->closed()) return SourceStatus::kEnd;
      *error = "no ground truth from the simulator yet";
      return SourceStatus::kSkip;
    }
    // First capture on the frame grid at or after the first pose (plus half an exposure).
    const int64_t first = feed_->newest() + half_exposure_us_;
    next_capture_us_ = (first + period_us_ - 1) / period_us_ * period_us_;
  }
  if (!feed_->WaitFor(*next_capture_us_ + half_exposure_us_, timeout)) {
    if (feed_->closed()) return SourceStatus::kEnd;
    *error = "simulator stalled: no ground truth at the capture time";
    return SourceStatus::kSkip;
  }
  // Behind? Skip to the newest capture whose exposure has ended.
  const int64_t newest = feed_->newest();
  const int64_t latest = (newest - half_exposure_us_) / period_us_ * period_us_;
  if (latest > *next_capture_us_) *next_capture_us_ = latest;

  const int64_t t = *next_capture_us_;
  render::RenderRequest req;
  req.world_from_camera = *feed_->At(t);
  if (half_exposure_us_ > 0) {
    req.has_exposure = true;
    req.world_from_camera_open = *feed_->At(t - half_exposure_us_);
    req.world_from_camera_close = *feed_->At(t + half_exposure_us_);
  }
  std::normal_distribution<double> walk(0.0, options_.gain_walk_sigma);
  gain_ = std::clamp(gain_ * (1.0 + walk(rng_)), options_.gain_min, options_.gain_max);
  req.gain = gain_;
  req.frame_index = static_cast<uint64_t>(index_);
  frame->image = renderer_->Render(req);
  frame->utime = t;
  frame->index = index_++;
  frame->name = "sim@" + std::to_string(t);
  *next_capture_us_ += period_us_;
  return SourceStatus::kOk;
}

std::string GroundTruthCamera::Describe() const {
  return "simulated camera " + std::to_string(options_.render.camera.width) + "x" +
         std::to_string(options_.render.camera.height) + " at " + std::to_string(options_.fps) +
         " Hz over " + renderer_->ground().description();
}

}  // namespace evp::camera
