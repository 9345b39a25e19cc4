#include "evp/slam/feature/scale_levels.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace evp::slam {

ScaleLevels ScaleLevels::Make(int num_levels, double scale_factor) {
  if (num_levels < 1 || !(scale_factor >= 1.0)) std::abort();
  ScaleLevels s;
  s.num_levels = num_levels;
  s.scale_factor = scale_factor;
  s.log_scale_factor = std::log(scale_factor);
  s.scale.resize(num_levels);
  s.inv_scale.resize(num_levels);
  s.sigma2.resize(num_levels);
  s.inv_sigma2.resize(num_levels);
  double scale = 1.0;
  for (int l = 0; l < num_levels; ++l) {
    s.scale[l] = static_cast<float>(scale);
    s.inv_scale[l] = static_cast<float>(1.0 / scale);
    s.sigma2[l] = static_cast<float>(scale * scale);
    s.inv_sigma2[l] = static_cast<float>(1.0 / (scale * scale));
    scale *= scale_factor;
  }
  return s;
}

int ScaleLevels::PredictLevel(double distance, double max_distance) const {
  if (!(distance > 0.0) || log_scale_factor <= 0.0) return 0;
  const double ratio = max_distance / distance;
  const int level = static_cast<int>(std::ceil(std::log(ratio) / log_scale_factor));
  return std::clamp(level, 0, num_levels - 1);
}

}  // namespace evp::slam
