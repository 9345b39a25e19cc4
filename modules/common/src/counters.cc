#include "evp/common/counters.h"

namespace evp {

void Counters::Add(const std::string& name, int64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  values_[name] += n;
}

int64_t Counters::Get(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = values_.find(name);
  return it == values_.end() ? 0 : it->second;
}

std::map<std::string, int64_t> Counters::Snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return values_;
}

int64_t Counters::SumPrefix(const std::string& prefix) const {
  std::lock_guard<std::mutex> lock(mutex_);
  int64_t sum = 0;
  for (auto it = values_.lower_bound(prefix); it != values_.end(); ++it) {
    if (it->first.compare(0, prefix.size(), prefix) != 0) break;
    sum += it->second;
  }
  return sum;
}

}  // namespace evp
