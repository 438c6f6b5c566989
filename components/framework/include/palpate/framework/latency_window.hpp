// LatencyWindow: the last N latencies, written wait-free from a delivery or loop thread,
// summarised (median, p99) from the status thread.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

namespace palpate {

class LatencyWindow {
 public:
  static constexpr size_t kSize = 2048;
  /// Real-time safe: two relaxed atomic stores.
  void add(double seconds) {
    const uint64_t i = count_.fetch_add(1, std::memory_order_relaxed);
    values_[i % kSize].store(static_cast<float>(seconds), std::memory_order_relaxed);
  }
  /// Allocates; call from a non-real-time thread. Returns false if empty.
  bool summary(double* median_s, double* p99_s) const {
    const uint64_t n = std::min<uint64_t>(count_.load(), kSize);
    if (n == 0) return false;
    std::vector<float> v(n);
    for (size_t i = 0; i < n; ++i) v[i] = values_[i].load(std::memory_order_relaxed);
    std::sort(v.begin(), v.end());
    *median_s = v[n / 2];
    *p99_s = v[std::min<size_t>(n - 1, static_cast<size_t>(n * 0.99))];
    return true;
  }
  uint64_t count() const { return count_.load(); }

 private:
  std::array<std::atomic<float>, kSize> values_{};
  std::atomic<uint64_t> count_{0};
};

}  // namespace palpate
