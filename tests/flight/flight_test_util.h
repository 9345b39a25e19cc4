#pragma once
/// Helpers shared by the flight tests: calm options, commands, running the simulator, feeding
/// it visual poses made from the true camera pose (delayed and noisy), cross-track errors.

#include <Eigen/Core>

#include <deque>
#include <functional>
#include <random>
#include <utility>

#include "evp/flight/flight_sim.h"

namespace evp::flight::ftest {

/// Calm air, default sensors, controller fed with the true state.
inline FlightOptions CalmTruthOptions(int64_t seed) {
  FlightOptions o;
  o.seed = seed;
  o.feedback = "truth";
  return o;
}

inline MissionCommand Cmd(int64_t id, int type) {
  MissionCommand c;
  c.id = id;
  c.type = type;
  return c;
}

inline MissionCommand Configure(int64_t id, const MissionSpec& m) {
  MissionCommand c = Cmd(id, kCmdConfigure);
  c.has_mission = true;
  c.mission = m;
  return c;
}

/// Runs for `seconds` of simulation time, calling `each` (if any) after every step.
inline void RunFor(FlightSim* sim, double seconds, const std::function<void()>& each = nullptr) {
  const int64_t n = static_cast<int64_t>(seconds / sim->dt_s() + 0.5);
  for (int64_t i = 0; i < n; ++i) {
    sim->Step();
    if (each) each();
  }
}

/// Runs until `done` or `max_seconds`; returns the simulated time it took (or max_seconds).
inline double RunUntil(FlightSim* sim, double max_seconds, const std::function<bool()>& done,
                       const std::function<void()>& each = nullptr) {
  const double t0 = sim->elapsed_s();
  while (sim->elapsed_s() - t0 < max_seconds) {
    sim->Step();
    if (each) each();
    if (done()) break;
  }
  return sim->elapsed_s() - t0;
}

/// A simulated SLAM: the true camera pose at 30 Hz, delivered `latency_s` later with white
/// position noise, world metric, origin at take-off.
class TruePoseFeed {
 public:
  TruePoseFeed(FlightSim* sim, double rate_hz, double latency_s, double noise_m, uint64_t seed)
      : sim_(sim), period_s_(1.0 / rate_hz), latency_s_(latency_s), noise_m_(noise_m), rng_(seed) {}
  /// Call after every step.
  void Tick() {
    if (sim_->elapsed_s() >= next_capture_s_) {
      next_capture_s_ += period_s_;
      const Eigen::Isometry3d wc = sim_->TrueWorldFromCamera();
      VisionPose p;
      p.utime = sim_->utime();
      p.metric = metric;
      p.tracking_state = tracking_state;
      p.reset_counter = reset_counter;
      p.camera_position_m = wc.translation() + noise_m_ * Eigen::Vector3d(n_(rng_), n_(rng_), n_(rng_));
      p.world_from_camera = Eigen::Quaterniond(wc.linear());
      if (distort) distort(&p);
      queue_.emplace_back(sim_->elapsed_s() + latency_s_, p);
    }
    while (!queue_.empty() && queue_.front().first <= sim_->elapsed_s()) {
      if (enabled) last_verdict = sim_->AddPose(queue_.front().second);
      queue_.pop_front();
    }
  }
  bool enabled = true;   ///< false: the SLAM stopped (nothing delivered)
  std::function<void(VisionPose*)> distort;  ///< if set: a wrong estimate (applied at capture)
  bool metric = true;
  int tracking_state = 1;
  int reset_counter = 0;
  PoseVerdict last_verdict = PoseVerdict::kIgnored;

 private:
  FlightSim* sim_;
  double period_s_, latency_s_, noise_m_;
  double next_capture_s_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
  std::deque<std::pair<double, VisionPose>> queue_;
};

/// Distance from p to the segment ab.
inline double DistanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

/// Distance from p to a polyline.
inline double DistanceToPolyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& line) {
  double best = 1e300;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    best = std::min(best, DistanceToSegment(p, line[i], line[i + 1]));
  }
  return best;
}

}  // namespace evp::flight::ftest
