#pragma once
/// Named event counters (rejects by reason, drops, ...), published in node_status_t.

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace evp {

/// A thread-safe map from counter name to count.
class Counters {
 public:
  /// Adds `n` to counter `name` (created at 0).
  void Add(const std::string& name, int64_t n = 1);
  /// Current value; 0 for an unknown name.
  int64_t Get(const std::string& name) const;
  /// A copy of every counter.
  std::map<std::string, int64_t> Snapshot() const;
  /// Sum of every counter whose name starts with `prefix`.
  int64_t SumPrefix(const std::string& prefix) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, int64_t> values_;
};

}  // namespace evp
