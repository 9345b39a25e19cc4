#include "evp/flight/wind.h"

#include <cmath>

#include "evp/common/options.h"

namespace evp::flight {

void WindOptions::Check() const {
  EVP_CONFIG_CHECK(mean_m_s.size() == 3, "wind.mean_m_s needs 3 values");
  for (double m : mean_m_s) EVP_CONFIG_CHECK(std::isfinite(m) && std::abs(m) < 40, "wind.mean_m_s out of range");
  EVP_CONFIG_CHECK(gust_sigma_m_s >= 0 && gust_sigma_m_s < 20, "wind.gust_sigma_m_s in [0, 20)");
  EVP_CONFIG_CHECK(gust_sigma_vertical_m_s >= 0 && gust_sigma_vertical_m_s < 10,
                   "wind.gust_sigma_vertical_m_s in [0, 10)");
  EVP_CONFIG_CHECK(gust_time_constant_s > 0, "wind.gust_time_constant_s must be > 0");
}

WindModel::WindModel(const WindOptions& options, uint64_t seed)
    : options_(options),
      mean_(options.mean_m_s[0], options.mean_m_s[1], options.mean_m_s[2]),
      rng_(seed) {}

Eigen::Vector3d WindModel::Step(double dt_s) {
  // Exact discretisation of dx = -x/T dt + sigma sqrt(2/T) dW.
  const double a = std::exp(-dt_s / options_.gust_time_constant_s);
  const double b = std::sqrt(1.0 - a * a);
  const double sigmas[3] = {options_.gust_sigma_m_s, options_.gust_sigma_m_s,
                            options_.gust_sigma_vertical_m_s};
  for (int i = 0; i < 3; ++i) gust_(i) = a * gust_(i) + b * sigmas[i] * normal_(rng_);
  return current();
}

}  // namespace evp::flight
