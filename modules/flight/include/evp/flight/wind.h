#pragma once
/// Wind: a constant mean plus gusts, each axis a first-order Gauss-Markov process
/// (Dryden-like), sampled once per simulation step from a seeded generator.

#include <Eigen/Core>

#include <random>
#include <vector>

namespace evp::flight {

struct WindOptions {
  std::vector<double> mean_m_s = {0.0, 0.0, 0.0};  ///< mean wind, world ENU
  double gust_sigma_m_s = 0.0;       ///< standard deviation of the horizontal gusts
  double gust_sigma_vertical_m_s = 0.0;  ///< standard deviation of the vertical gusts
  double gust_time_constant_s = 2.0;  ///< correlation time of the gusts

  template <class V>
  void Fields(V& v) {
    v("mean_m_s", mean_m_s, "m/s, world x y z");
    v("gust_sigma_m_s", gust_sigma_m_s, "m/s");
    v("gust_sigma_vertical_m_s", gust_sigma_vertical_m_s, "m/s");
    v("gust_time_constant_s", gust_time_constant_s, "s");
  }
  void Check() const;
};

/// The wind at the vehicle. Deterministic for a seed.
class WindModel {
 public:
  WindModel(const WindOptions& options, uint64_t seed);
  /// Advances the gust processes by dt_s and returns the wind now, world, m/s.
  Eigen::Vector3d Step(double dt_s);
  Eigen::Vector3d current() const { return mean_ + gust_; }

 private:
  WindOptions options_;
  Eigen::Vector3d mean_;
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace evp::flight
