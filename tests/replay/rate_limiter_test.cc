#include "replay/rate_limiter.h"

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>

namespace socnav::replay {
namespace {

using std::chrono::milliseconds;

TEST(ReplayRateLimiter, MinSizeGatesSamplesOnly) {
  RateLimiter limiter(RateLimiterOptions::MinSize(3));
  EXPECT_FALSE(limiter.CanSample(1));
  limiter.Insert(2);
  EXPECT_FALSE(limiter.CanSample(1));
  limiter.Insert(1);
  EXPECT_TRUE(limiter.CanSample(1));
  EXPECT_TRUE(limiter.CanSample(1000000));
  EXPECT_TRUE(limiter.CanInsert(1000000));
  limiter.Delete(1);  // size 2 < 3 again
  EXPECT_FALSE(limiter.CanSample(1));
}

TEST(ReplayRateLimiter, SampleToInsertRatioByHand) {
  // spi 2, min size 2, error buffer 3: diff = 2 * inserts - samples kept in [4 - 3, 4 + 3].
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(2.0, 2, 3.0));
  EXPECT_DOUBLE_EQ(limiter.options().min_diff, 1.0);
  EXPECT_DOUBLE_EQ(limiter.options().max_diff, 7.0);
  EXPECT_TRUE(limiter.CanInsert(2));   // size 2 <= min size: always
  EXPECT_TRUE(limiter.CanInsert(3));   // diff after 6 <= 7
  EXPECT_FALSE(limiter.CanInsert(4));  // diff after 8 > 7
  limiter.Insert(1);
  EXPECT_FALSE(limiter.CanSample(1));  // size 1 < 2
  limiter.Insert(2);                   // inserts 3, diff 6
  EXPECT_FALSE(limiter.CanInsert(1));  // diff after 8 > 7
  EXPECT_TRUE(limiter.CanSample(5));   // diff after 1 >= 1
  EXPECT_FALSE(limiter.CanSample(6));  // diff after 0 < 1
  limiter.Sample(3);                   // diff 3
  EXPECT_TRUE(limiter.CanInsert(2));   // diff after 7
  EXPECT_FALSE(limiter.CanInsert(3));  // diff after 9
  EXPECT_TRUE(limiter.CanSample(2));   // diff after 1
  EXPECT_FALSE(limiter.CanSample(3));
  limiter.Delete(2);  // size 1: sampling stops, inserts free up to min size
  EXPECT_FALSE(limiter.CanSample(1));
  EXPECT_TRUE(limiter.CanInsert(1));  // size after 2 <= 2
  const RateLimiterCounters c = limiter.counters();
  EXPECT_EQ(c.inserts, 3);
  EXPECT_EQ(c.samples, 3);
  EXPECT_EQ(c.deletes, 2);
}

TEST(ReplayRateLimiter, RejectsOptionsThatCouldDeadlock) {
  EXPECT_THROW(RateLimiter(RateLimiterOptions::SampleToInsertRatio(4.0, 10, 3.9)),
               std::invalid_argument);
  EXPECT_NO_THROW(RateLimiter(RateLimiterOptions::SampleToInsertRatio(4.0, 10, 4.0)));
  EXPECT_THROW(RateLimiter(RateLimiterOptions::MinSize(0)), std::invalid_argument);
  EXPECT_THROW(RateLimiter({0.0, 1, -10, 10}), std::invalid_argument);
  EXPECT_THROW(RateLimiter({1.0, 1, 5, 4}), std::invalid_argument);
}

TEST(ReplayRateLimiter, BlockingWaitTimesOut) {
  std::mutex mu;
  RateLimiter limiter(RateLimiterOptions::MinSize(2));
  std::unique_lock<std::mutex> lock(mu);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(limiter.AwaitCanSample(lock, 1, milliseconds(30)), WaitStatus::kTimeout);
  EXPECT_GE(std::chrono::steady_clock::now() - start, milliseconds(30));
  EXPECT_TRUE(lock.owns_lock());
  EXPECT_EQ(limiter.AwaitCanInsert(lock, 1, milliseconds(0)), WaitStatus::kOk);
  const RateLimiterCounters c = limiter.counters();
  EXPECT_EQ(c.sample_waits, 1);
  EXPECT_EQ(c.sample_timeouts, 1);
  EXPECT_EQ(c.insert_waits, 0);
}

TEST(ReplayRateLimiter, BlockingWaitWakesOnInsert) {
  std::mutex mu;
  RateLimiter limiter(RateLimiterOptions::MinSize(2));
  std::thread inserter([&] {
    for (int i = 0; i < 2; ++i) {
      std::this_thread::sleep_for(milliseconds(10));
      std::lock_guard<std::mutex> lock(mu);
      limiter.Insert(1);
    }
  });
  std::unique_lock<std::mutex> lock(mu);
  EXPECT_EQ(limiter.AwaitCanSample(lock, 1, std::chrono::nanoseconds::max()), WaitStatus::kOk);
  EXPECT_EQ(limiter.counters().inserts, 2);
  lock.unlock();
  inserter.join();
}

TEST(ReplayRateLimiter, InsertWaitsForSamplesUnderARatio) {
  std::mutex mu;
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(1.0, 1, 1.0));  // diff in [0, 2]
  limiter.Insert(2);
  std::thread sampler([&] {
    std::this_thread::sleep_for(milliseconds(10));
    std::lock_guard<std::mutex> lock(mu);
    limiter.Sample(1);
  });
  std::unique_lock<std::mutex> lock(mu);
  EXPECT_FALSE(limiter.CanInsert(1));
  EXPECT_EQ(limiter.AwaitCanInsert(lock, 1, std::chrono::seconds(10)), WaitStatus::kOk);
  lock.unlock();
  sampler.join();
}

TEST(ReplayRateLimiter, CancelWakesWaitersAndLaterCalls) {
  std::mutex mu;
  RateLimiter limiter(RateLimiterOptions::MinSize(5));
  std::thread canceller([&] {
    std::this_thread::sleep_for(milliseconds(10));
    std::lock_guard<std::mutex> lock(mu);
    limiter.Cancel();
  });
  std::unique_lock<std::mutex> lock(mu);
  EXPECT_EQ(limiter.AwaitCanSample(lock, 1, std::chrono::nanoseconds::max()),
            WaitStatus::kCancelled);
  EXPECT_EQ(limiter.AwaitCanInsert(lock, 1, milliseconds(0)), WaitStatus::kCancelled);
  lock.unlock();
  canceller.join();
}

TEST(ReplayRateLimiter, RestorePutsTheDiffMidBuffer) {
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(2.0, 10, 8.0));  // [12, 28]
  limiter.Restore(100);
  EXPECT_EQ(limiter.counters().inserts, 100);
  EXPECT_EQ(limiter.counters().samples, 180);  // diff 20
  EXPECT_TRUE(limiter.CanInsert(4));
  EXPECT_FALSE(limiter.CanInsert(5));
  EXPECT_TRUE(limiter.CanSample(8));
  EXPECT_FALSE(limiter.CanSample(9));
  RateLimiter free(RateLimiterOptions::MinSize(10));
  free.Restore(100);
  EXPECT_EQ(free.counters().inserts, 100);
  EXPECT_TRUE(free.CanSample(1000));
  EXPECT_TRUE(free.CanInsert(1000));
}

}  // namespace
}  // namespace socnav::replay
