// A single-slot hand-over between two threads: one atomic pointer, std::unique_ptr in and out.
//
// Lock-free and allocation-free on both sides (moving a unique_ptr does not allocate), so the
// haptic loop may use it. What it holds is owned by the mailbox until taken; whoever takes an
// object owns it and decides which thread frees it.
#pragma once

#include <atomic>
#include <memory>

namespace palpate::collision {

template <typename T>
class Mailbox {
 public:
  static_assert(std::atomic<T*>::is_always_lock_free, "the loop side must not lock");

  Mailbox() = default;
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;
  ~Mailbox() { delete slot_.load(std::memory_order_acquire); }

  /// Puts `next` in the slot and returns what was there (null if it was empty).
  std::unique_ptr<T> exchange(std::unique_ptr<T> next) {
    return std::unique_ptr<T>(slot_.exchange(next.release(), std::memory_order_acq_rel));
  }
  /// Empties the slot; null if it was empty.
  std::unique_ptr<T> take() { return exchange(nullptr); }
  /// Moves `next` into the slot only if the slot is empty; else leaves `next` as it was.
  bool try_put(std::unique_ptr<T>& next) {
    T* expected = nullptr;
    if (!slot_.compare_exchange_strong(expected, next.get(), std::memory_order_acq_rel)) return false;
    next.release();
    return true;
  }
  bool empty() const { return slot_.load(std::memory_order_acquire) == nullptr; }

 private:
  std::atomic<T*> slot_{nullptr};
};

}  // namespace palpate::collision
