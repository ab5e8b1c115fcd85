#include "replay/rate_limiter.h"

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <future>
#include <mutex>
#include <optional>
#include <utility>

#include "tests/support/wait_until.h"

namespace socnav::replay {
namespace {

using std::chrono::milliseconds;

// What a blocking wait returned, and the limiter's counters as the waiter saw them then.
struct WaitOutcome {
  WaitStatus status = WaitStatus::kOk;
  RateLimiterCounters seen;
};

// One of a limiter's blocking waits run on its own thread with the owner's mutex `mu`, so that a
// test can see it block before it lets it go on. Its destructor cancels the limiter and makes
// room on both sides before joining, so a failing test never leaves the thread blocked.
class Waiter {
 public:
  using Wait = std::function<WaitStatus(std::unique_lock<std::mutex>&)>;

  // Starts `wait` (an Await call on `limiter`) with `mu` held.
  Waiter(std::mutex& mu, RateLimiter& limiter, Wait wait) : mu_(mu), limiter_(limiter) {
    outcome_ = std::async(std::launch::async, [this, wait = std::move(wait)] {
      std::unique_lock<std::mutex> lock(mu_);
      WaitOutcome outcome;
      outcome.status = wait(lock);
      outcome.seen = limiter_.counters();
      returned_ = true;
      return outcome;
    });
  }
  ~Waiter() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      limiter_.Cancel();
      limiter_.Restore(1 << 20);  // wakes the waiter too, should Cancel not
    }
    if (outcome_.valid()) outcome_.wait();
  }
  Waiter(const Waiter&) = delete;
  Waiter& operator=(const Waiter&) = delete;

  // Whether, within 30 s, the wait is seen blocked in the limiter: it counts a call that has to
  // block (`waits`: sample_waits or insert_waits) with `mu` held and can release `mu` only by
  // waiting or by returning, so the count seen under `mu` before it returned means it waits.
  bool Blocked(int64_t RateLimiterCounters::*waits) {
    bool blocked = false;
    const bool settled = test_support::WaitUntil(
        [&] {
          std::lock_guard<std::mutex> lock(mu_);
          blocked = !returned_ && limiter_.counters().*waits == 1;
          return blocked || returned_;
        },
        std::chrono::seconds(30));
    return settled && blocked;
  }

  // Whether the wait returns within `timeout`.
  bool ReturnedWithin(std::chrono::nanoseconds timeout) const {
    return outcome_.wait_for(timeout) == std::future_status::ready;
  }

  // What the wait returned, once it has (within 30 s), else nothing.
  std::optional<WaitOutcome> Finish() {
    if (outcome_.wait_for(std::chrono::seconds(30)) != std::future_status::ready) {
      return std::nullopt;
    }
    return outcome_.get();
  }

 private:
  std::mutex& mu_;
  RateLimiter& limiter_;
  bool returned_ = false;  // guarded by mu_
  std::future<WaitOutcome> outcome_;
};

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
  Waiter waiter(mu, limiter, [&](std::unique_lock<std::mutex>& lock) {
    return limiter.AwaitCanSample(lock, 1, std::chrono::nanoseconds::max());
  });
  ASSERT_TRUE(waiter.Blocked(&RateLimiterCounters::sample_waits));
  {
    std::lock_guard<std::mutex> lock(mu);
    limiter.Insert(1);  // wakes it, one short of min size
  }
  // A waiter that went ahead at this wake-up would have returned by now (this can only miss
  // such a fault on a very slow machine, never fail a correct wait).
  EXPECT_FALSE(waiter.ReturnedWithin(milliseconds(50))) << "it went ahead at one item";
  {
    std::lock_guard<std::mutex> lock(mu);
    limiter.Insert(1);
  }
  const std::optional<WaitOutcome> outcome = waiter.Finish();
  ASSERT_TRUE(outcome.has_value()) << "the wait did not end after the inserts";
  EXPECT_EQ(outcome->status, WaitStatus::kOk);
  EXPECT_EQ(outcome->seen.inserts, 2) << "it went ahead before min size was stored";
  EXPECT_EQ(outcome->seen.sample_waits, 1);
  EXPECT_EQ(outcome->seen.sample_timeouts, 0);
}

TEST(ReplayRateLimiter, InsertWaitsForSamplesUnderARatio) {
  std::mutex mu;
  RateLimiter limiter(RateLimiterOptions::SampleToInsertRatio(1.0, 1, 1.0));  // diff in [0, 2]
  limiter.Insert(2);
  EXPECT_FALSE(limiter.CanInsert(1));
  Waiter waiter(mu, limiter, [&](std::unique_lock<std::mutex>& lock) {
    return limiter.AwaitCanInsert(lock, 1, std::chrono::seconds(60));
  });
  ASSERT_TRUE(waiter.Blocked(&RateLimiterCounters::insert_waits));
  {
    std::lock_guard<std::mutex> lock(mu);
    limiter.Sample(1);
  }
  const std::optional<WaitOutcome> outcome = waiter.Finish();
  ASSERT_TRUE(outcome.has_value()) << "the wait did not end after the sample";
  EXPECT_EQ(outcome->status, WaitStatus::kOk);
  EXPECT_EQ(outcome->seen.samples, 1) << "it went ahead before the sample";
  EXPECT_EQ(outcome->seen.insert_waits, 1);
  EXPECT_EQ(outcome->seen.insert_timeouts, 0);
}

TEST(ReplayRateLimiter, CancelWakesWaitersAndLaterCalls) {
  std::mutex mu;
  RateLimiter limiter(RateLimiterOptions::MinSize(5));
  Waiter waiter(mu, limiter, [&](std::unique_lock<std::mutex>& lock) {
    return limiter.AwaitCanSample(lock, 1, std::chrono::nanoseconds::max());
  });
  ASSERT_TRUE(waiter.Blocked(&RateLimiterCounters::sample_waits));
  {
    std::lock_guard<std::mutex> lock(mu);
    limiter.Cancel();
  }
  const std::optional<WaitOutcome> outcome = waiter.Finish();
  ASSERT_TRUE(outcome.has_value()) << "Cancel did not wake the waiter";
  EXPECT_EQ(outcome->status, WaitStatus::kCancelled);
  EXPECT_EQ(outcome->seen.inserts, 0);
  std::unique_lock<std::mutex> lock(mu);
  EXPECT_EQ(limiter.AwaitCanInsert(lock, 1, milliseconds(0)), WaitStatus::kCancelled);
  EXPECT_EQ(limiter.AwaitCanSample(lock, 1, std::chrono::nanoseconds::max()),
            WaitStatus::kCancelled);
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
