#pragma once
/// Time at API boundaries is int64 microseconds.

#include <cstdint>

namespace evp {

/// Wall-clock time, microseconds since the Unix epoch (what message utime fields hold).
int64_t WallTimeUs();

/// Monotonic time, microseconds since an arbitrary origin (for durations and deadlines).
int64_t MonotonicUs();

/// CPU time consumed so far by the calling thread, milliseconds (for per-call CPU costs).
double ThreadCpuMs();

/// Seconds to microseconds, rounded to nearest.
constexpr int64_t SecondsToUs(double s) { return static_cast<int64_t>(s * 1e6 + (s >= 0 ? 0.5 : -0.5)); }

/// Microseconds to seconds.
constexpr double UsToSeconds(int64_t us) { return static_cast<double>(us) * 1e-6; }

}  // namespace evp
