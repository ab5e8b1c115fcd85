#pragma once
// Reverb's rate limiter: keeps the ratio of samples to inserts near samples_per_insert once the
// table holds min_size_to_sample items. With diff = inserts * samples_per_insert - samples,
//   an insert of n may go ahead while size + n <= min_size_to_sample, or while the diff after it
//   is <= max_diff;
//   a sample of n may go ahead once size >= min_size_to_sample and the diff after it is >=
//   min_diff.
// Not thread-safe by itself: the owner's mutex guards it, and the blocking waits take the
// owner's lock (released while waiting, as a condition variable does).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <mutex>

namespace socnav::replay {

struct RateLimiterOptions {
  double samples_per_insert = 1.0;
  int64_t min_size_to_sample = 1;
  double min_diff = -std::numeric_limits<double>::infinity();
  double max_diff = std::numeric_limits<double>::infinity();

  // Samples wait for min_size items; nothing else limits either side.
  static RateLimiterOptions MinSize(int64_t min_size);
  // Reverb's SampleToInsertRatio: diff kept within spi * min_size +- error_buffer.
  static RateLimiterOptions SampleToInsertRatio(double samples_per_insert, int64_t min_size,
                                                double error_buffer);
};

enum class WaitStatus { kOk, kTimeout, kCancelled };

struct RateLimiterCounters {
  int64_t inserts = 0;
  int64_t samples = 0;
  int64_t deletes = 0;
  int64_t insert_waits = 0;  // calls that had to block
  int64_t sample_waits = 0;
  int64_t insert_timeouts = 0;
  int64_t sample_timeouts = 0;
};

class RateLimiter {
 public:
  // Throws std::invalid_argument on spi <= 0, min size < 1, min_diff > max_diff, or a buffer
  // narrower than 2 * max(1, spi) (which could block both sides forever).
  explicit RateLimiter(const RateLimiterOptions& options);

  // Whether `n` (>= 1) inserts may go ahead now.
  bool CanInsert(int64_t n) const;
  // Whether `n` (>= 1) samples may go ahead now.
  bool CanSample(int64_t n) const;

  // Records n inserts / samples / deletions (evictions) and wakes the waiters.
  void Insert(int64_t n);
  void Sample(int64_t n);
  void Delete(int64_t n);

  // Blocks, with `lock` held on entry and exit, until CanInsert(n) / CanSample(n), `timeout`
  // passes (nanoseconds::max(): never) or Cancel(); says which.
  WaitStatus AwaitCanInsert(std::unique_lock<std::mutex>& lock, int64_t n,
                            std::chrono::nanoseconds timeout);
  WaitStatus AwaitCanSample(std::unique_lock<std::mutex>& lock, int64_t n,
                            std::chrono::nanoseconds timeout);

  // Wakes every waiter with kCancelled; later waits return kCancelled at once. Call it with the
  // owner's mutex held.
  void Cancel();

  // Starts over with `live_items` already stored (after recovery from disk) and the diff in the
  // middle of the error buffer, as if sampling had kept pace.
  void Restore(int64_t live_items);

  RateLimiterCounters counters() const { return counters_; }
  const RateLimiterOptions& options() const { return options_; }

 private:
  template <typename Ready>
  WaitStatus Await(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                   std::chrono::nanoseconds timeout, Ready ready, int64_t* waits,
                   int64_t* timeouts);
  void WakeAll();

  RateLimiterOptions options_;
  RateLimiterCounters counters_;
  bool cancelled_ = false;
  std::condition_variable insert_cv_;
  std::condition_variable sample_cv_;
};

}  // namespace socnav::replay
