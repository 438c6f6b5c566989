// Subscription<T>: a callback on the vendor's receive thread and/or a non-blocking
// latest-value box.
//
// Samples are deserialized straight into one of three preallocated slots (a triple
// buffer): the delivery side fills a private slot and swaps it in with one atomic
// exchange; the reader swaps it out with another. The reader never waits and never sees a
// half-written sample; after the first few samples of a given size neither side allocates
// (vectors keep their capacity). Deliveries from several vendor threads are serialized by a
// mutex that only delivery threads take.
//
// Hostile or broken writers: a sample longer than limit_bytes() is dropped before it is
// decoded (a 10^6-element array would otherwise grow every slot for good, on the loop's
// thread; the Fast DDS backend refuses it before reassembling it, docs/hostile_input.md), and an accept() predicate may refuse a decoded sample before it becomes the
// latest value, so a bad sample never displaces the good one before it. Both are counted in
// status().
#pragma once

#include <palpate/dds/participant.hpp>

#include <atomic>
#include <functional>
#include <limits>
#include <mutex>

namespace palpate::dds {

template <class T>
struct Latest {
  const T* sample = nullptr;  ///< null until the first sample; valid until the next latest()
  SampleInfo info;
  bool fresh = false;         ///< arrived since the previous latest()
  /// Seconds since delivery, on the monotonic clock; infinite if no sample yet.
  double age_s() const {
    return sample ? static_cast<double>(steady_ns() - info.reception_steady_ns) * 1e-9
                  : std::numeric_limits<double>::infinity();
  }
};

template <class T>
class Subscription : private detail::SampleSink {
 public:
  using Callback = std::function<void(const T& sample, const SampleInfo& info)>;
  /// False: the sample is dropped (no callback, not the latest value) and counted as refused.
  using Accept = std::function<bool(const T& sample, const SampleInfo& info)>;

  /// `callback` (may be empty) runs on a vendor thread for every sample.
  Subscription(Participant& participant, const std::string& ros_topic, const QosProfile& qos,
               Callback callback = {})
      : topic_(ros_topic), callback_(std::move(callback)) {
    impl_ = participant.create_reader(ros_topic, type_support<T>(), qos, this);
  }
  ~Subscription() override { impl_.reset(); }  // stop deliveries before the slots go
  Subscription(const Subscription&) = delete;
  Subscription& operator=(const Subscription&) = delete;

  /// The newest sample. Wait-free; call from one thread only.
  Latest<T> latest() {
    Latest<T> out;
    bool fresh = false;
    if (shared_.load(std::memory_order_acquire) & kFresh) {
      reader_ = shared_.exchange(reader_, std::memory_order_acq_rel) & kIndex;
      fresh = true;
    }
    Slot& s = slots_[reader_];
    if (s.valid) {
      out.sample = &s.value;
      out.info = s.info;
      out.fresh = fresh;
    }
    return out;
  }

  /// Serialized samples longer than `max_bytes` (encapsulation included) are dropped undecoded.
  /// Call before samples flow (configure); default: no limit.
  void limit_bytes(size_t max_bytes) { max_bytes_.store(max_bytes, std::memory_order_relaxed); }
  size_t max_bytes() const { return max_bytes_.load(std::memory_order_relaxed); }
  /// Call before samples flow (configure); the predicate runs on the delivery thread and must
  /// not allocate on a real-time port.
  void accept(Accept predicate) {
    std::lock_guard<std::mutex> lock(delivery_mutex_);
    accept_ = std::move(predicate);
  }

  EndpointStatus status() const {
    EndpointStatus st = impl_->status();
    st.received = received_.load(std::memory_order_relaxed);
    st.malformed = malformed_.load(std::memory_order_relaxed);
    st.oversized = oversized_.load(std::memory_order_relaxed);
    st.refused = refused_.load(std::memory_order_relaxed);
    return st;
  }
  int matched() const { return impl_->status().matched; }
  const std::string& topic() const { return topic_; }

 private:
  static constexpr unsigned kIndex = 3u;
  static constexpr unsigned kFresh = 4u;
  /// A slot that last held a sample longer than this starts afresh before the next one is
  /// decoded into it, so a huge sample on a port without a byte limit (a may-allocate callback:
  /// a scene mesh, a cloud) is kept while it is a latest value, not in all three slots for
  /// good. A limited port (256 KiB) never reaches it: its slots keep their capacity.
  static constexpr size_t kKeptSlotBytes = 1 << 20;
  struct Slot {
    T value{};
    SampleInfo info;
    bool valid = false;
    size_t bytes = 0;  ///< serialized length of the sample last decoded here
  };

  size_t max_sample_bytes() const override { return max_bytes_.load(std::memory_order_relaxed); }
  void oversized() override { oversized_.fetch_add(1, std::memory_order_relaxed); }
  void deliver(const uint8_t* data, size_t length, const SampleInfo& info) override {
    if (length > max_bytes_.load(std::memory_order_relaxed)) {
      oversized_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    std::lock_guard<std::mutex> lock(delivery_mutex_);
    Slot& s = slots_[writer_];
    // The writer-side slot is private until the exchange below, so a sample that fails
    // half-way leaves nothing visible; it is overwritten by the next delivery.
    if (s.bytes > kKeptSlotBytes) {
      s.value = T{};
      detail::release_freed_memory_soon();
    }
    s.bytes = length;
    if (!type_support<T>().deserialize(data, length, &s.value)) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    if (accept_ && !accept_(s.value, info)) {
      refused_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    s.info = info;
    s.valid = true;
    received_.fetch_add(1, std::memory_order_relaxed);
    if (callback_) callback_(s.value, s.info);
    writer_ = shared_.exchange(writer_ | kFresh, std::memory_order_acq_rel) & kIndex;
  }

  std::string topic_;
  Callback callback_;
  Accept accept_;
  Slot slots_[3];
  unsigned writer_ = 0;
  unsigned reader_ = 1;
  std::atomic<unsigned> shared_{2};
  std::mutex delivery_mutex_;
  std::atomic<uint64_t> received_{0};
  std::atomic<uint64_t> malformed_{0};
  std::atomic<uint64_t> oversized_{0};
  std::atomic<uint64_t> refused_{0};
  std::atomic<size_t> max_bytes_{std::numeric_limits<size_t>::max()};
  std::unique_ptr<detail::ReaderImpl> impl_;
};

}  // namespace palpate::dds
