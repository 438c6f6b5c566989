// RateGuard on hand-made reception timelines (times in ns, monotonic). The integration test
// (hostile.input) can only show the guard where the vendor hands over more samples than the
// bound; these show what it admits and drops at any rate, independent of machine load.
#include <palpate/framework/rate_guard.hpp>

#include <gtest/gtest.h>

using palpate::RateGuard;

namespace {
constexpr int64_t kUs = 1'000;
constexpr int64_t kMs = 1'000'000;
constexpr int64_t kS = 1'000'000'000;
}  // namespace

TEST(RateGuard, TheDesignRateWithJitterIsNeverDropped) {
  RateGuard g(2000.0, RateGuard::kLoopBurst);
  int64_t t = kS;
  for (int i = 0; i < 10000; ++i) {
    t += kMs + ((i % 5) - 2) * 300 * kUs;  // 1 kHz, +-0.6 ms
    ASSERT_TRUE(g.admit(t)) << i;
  }
  EXPECT_EQ(g.excess(), 0u);
}

TEST(RateGuard, TenTimesTheBoundAdmitsTheBoundPlusTheBurst) {
  RateGuard g(2000.0, 100);
  int admitted = 0;
  for (int i = 0; i < 20000; ++i) admitted += g.admit(kS + i * 50 * kUs);  // 20 kHz for 1 s
  // 1 s at 2 kHz, plus the burst held at the start.
  EXPECT_NEAR(admitted, 2000 + 100, 2);
  EXPECT_EQ(g.excess(), 20000u - admitted);
}

TEST(RateGuard, ACatchUpBurstAfterAStallIsAdmittedUpToTheBurst) {
  RateGuard g(2000.0, RateGuard::kLoopBurst);
  int64_t t = kS;
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(g.admit(t += kMs));
  // A 200 ms stall, then 150 samples handed over 2 us apart: the first 100 pass, the rest
  // are counted.
  t += 200 * kMs;
  int admitted = 0;
  for (int i = 0; i < 150; ++i) admitted += g.admit(t += 2 * kUs);
  EXPECT_EQ(admitted, 100);
  EXPECT_EQ(g.excess(), 50u);
  // And the stream after it is whole again once tokens refill (at 2 kHz, 1 kHz refills).
  t += 100 * kMs;
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(g.admit(t += kMs)) << i;
}

TEST(RateGuard, AReceptionTimeGoingBackwardsGrantsNothing) {
  RateGuard g(1000.0, 10);
  int64_t t = kS;
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(g.admit(t));  // the burst, all at one instant
  EXPECT_FALSE(g.admit(t - 500 * kMs));                  // an older time must not refill
  EXPECT_FALSE(g.admit(t));
  EXPECT_TRUE(g.admit(t + 1 * kMs));
  EXPECT_EQ(g.excess(), 2u);
}
