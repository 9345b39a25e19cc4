#pragma once
/// Order statistics of samples (timings, errors): one definition for every program and test.
///
/// Percentile uses linear interpolation between closest ranks (the "type 7" estimator of R and
/// NumPy's default), so Percentile(v, 0.5) is the usual median (mean of the two middle values for
/// an even count). Empty input gives 0: callers that must tell "no samples" apart check empty().

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <vector>

namespace evp {

/// The q-quantile (q in [0, 1], clamped) of `v`, interpolated linearly; 0 for no samples.
inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

/// The median of `v` (Percentile(v, 0.5)); 0 for no samples.
inline double Median(std::vector<double> v) { return Percentile(std::move(v), 0.5); }

/// The arithmetic mean of `v`; 0 for no samples.
inline double Mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

}  // namespace evp
