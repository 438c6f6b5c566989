// Interposes glibc's allocator in the test binary: every malloc-family call (operator new,
// Eigen, KDL, the C libraries all end there) made by a counting thread is counted.
#include "alloc_counter.hpp"

#include <cstddef>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace palpate::test {
thread_local bool AllocStats::counting = false;
thread_local size_t AllocStats::count = 0;
}  // namespace palpate::test

using palpate::test::AllocStats;

// A breakpoint target: `gdb -ex 'break palpate_counted_allocation'` shows who allocated.
extern "C" __attribute__((noinline)) void palpate_counted_allocation() { asm volatile(""); }

extern "C" {
void* malloc(size_t n) {
  if (AllocStats::counting) ++AllocStats::count, palpate_counted_allocation();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t s) {
  if (AllocStats::counting) ++AllocStats::count, palpate_counted_allocation();
  return __libc_calloc(n, s);
}
void* realloc(void* p, size_t n) {
  if (AllocStats::counting) ++AllocStats::count, palpate_counted_allocation();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t a, size_t n) {
  if (AllocStats::counting) ++AllocStats::count, palpate_counted_allocation();
  return __libc_memalign(a, n);
}
void* memalign(size_t a, size_t n) {
  if (AllocStats::counting) ++AllocStats::count, palpate_counted_allocation();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  if (AllocStats::counting) ++AllocStats::count, palpate_counted_allocation();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
void free(void* p) { __libc_free(p); }
}
