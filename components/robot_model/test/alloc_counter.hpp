// Counts heap allocations made by the current thread while a NoAllocScope is alive: the
// test for "does not allocate". Replaces the global operator new of the test binary.
#pragma once

#include <cstddef>

namespace palpate::test {
struct AllocStats {
  static thread_local bool counting;
  static thread_local size_t count;
};
class CountAllocations {
 public:
  CountAllocations() {
    AllocStats::count = 0;
    AllocStats::counting = true;
  }
  ~CountAllocations() { AllocStats::counting = false; }
  size_t count() const { return AllocStats::count; }
};
}  // namespace palpate::test
