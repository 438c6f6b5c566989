// A relay written against raw Fast DDS (fastddsgen's JointState_PubSubType, no palpate code):
// sample on topic A → (listener, on the delivering thread) → write on topic B → a reader.
// The allocation baseline of the vendor itself for the loop-path test.
#pragma once

#include <memory>
#include <string>

namespace palpate::test {

class RawFastRelay {
 public:
  /// Same QoS as palpate's "loop" (A) and "command_reliable" (B) profiles.
  RawFastRelay(int domain, const std::string& topic_a, const std::string& topic_b);
  ~RawFastRelay();
  bool matched() const;
  /// Publishes one 7-joint sample on A; the relay republishes it on B.
  void publish_a(unsigned stamp_ns);
  unsigned long relayed() const;
  unsigned long received_b() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palpate::test
