#include "replay/rate_limiter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace socnav::replay {

RateLimiterOptions RateLimiterOptions::MinSize(int64_t min_size) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return {1.0, min_size, -kInf, kInf};
}

RateLimiterOptions RateLimiterOptions::SampleToInsertRatio(double samples_per_insert,
                                                           int64_t min_size, double error_buffer) {
  const double offset = samples_per_insert * static_cast<double>(min_size);
  return {samples_per_insert, min_size, offset - error_buffer, offset + error_buffer};
}

RateLimiter::RateLimiter(const RateLimiterOptions& options) : options_(options) {
  if (!(options.samples_per_insert > 0.0)) {
    throw std::invalid_argument("RateLimiter: samples_per_insert must be > 0, got " +
                                std::to_string(options.samples_per_insert));
  }
  if (options.min_size_to_sample < 1) {
    throw std::invalid_argument("RateLimiter: min_size_to_sample must be >= 1, got " +
                                std::to_string(options.min_size_to_sample));
  }
  if (!(options.min_diff <= options.max_diff)) {
    throw std::invalid_argument("RateLimiter: min_diff must not exceed max_diff");
  }
  if (options.max_diff - options.min_diff < 2.0 * std::max(1.0, options.samples_per_insert)) {
    throw std::invalid_argument(
        "RateLimiter: the error buffer must be >= max(1, samples_per_insert); a smaller one "
        "could block both inserts and samples for good");
  }
}

bool RateLimiter::CanInsert(int64_t n) const {
  if (counters_.inserts + n - counters_.deletes <= options_.min_size_to_sample) return true;
  const double diff = static_cast<double>(counters_.inserts + n) * options_.samples_per_insert -
                      static_cast<double>(counters_.samples);
  return diff <= options_.max_diff;
}

bool RateLimiter::CanSample(int64_t n) const {
  if (counters_.inserts - counters_.deletes < options_.min_size_to_sample) return false;
  const double diff = static_cast<double>(counters_.inserts) * options_.samples_per_insert -
                      static_cast<double>(counters_.samples + n);
  return diff >= options_.min_diff;
}

void RateLimiter::Insert(int64_t n) {
  counters_.inserts += n;
  WakeAll();
}

void RateLimiter::Sample(int64_t n) {
  counters_.samples += n;
  WakeAll();
}

void RateLimiter::Delete(int64_t n) {
  counters_.deletes += n;
  WakeAll();
}

void RateLimiter::Cancel() {
  cancelled_ = true;
  WakeAll();
}

void RateLimiter::Restore(int64_t live_items) {
  const bool bounded = std::isfinite(options_.min_diff) && std::isfinite(options_.max_diff);
  const double middle = bounded ? (options_.min_diff + options_.max_diff) / 2.0 : 0.0;
  const double samples = static_cast<double>(live_items) * options_.samples_per_insert - middle;
  counters_.inserts = live_items;
  counters_.deletes = 0;
  counters_.samples = samples > 0.0 ? std::llround(samples) : 0;
  WakeAll();
}

WaitStatus RateLimiter::AwaitCanInsert(std::unique_lock<std::mutex>& lock, int64_t n,
                                       std::chrono::nanoseconds timeout) {
  return Await(
      lock, insert_cv_, timeout, [this, n] { return CanInsert(n); }, &counters_.insert_waits,
      &counters_.insert_timeouts);
}

WaitStatus RateLimiter::AwaitCanSample(std::unique_lock<std::mutex>& lock, int64_t n,
                                       std::chrono::nanoseconds timeout) {
  return Await(
      lock, sample_cv_, timeout, [this, n] { return CanSample(n); }, &counters_.sample_waits,
      &counters_.sample_timeouts);
}

template <typename Ready>
WaitStatus RateLimiter::Await(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                              std::chrono::nanoseconds timeout, Ready ready, int64_t* waits,
                              int64_t* timeouts) {
  if (cancelled_) return WaitStatus::kCancelled;
  if (ready()) return WaitStatus::kOk;
  ++*waits;
  const auto done = [&] { return cancelled_ || ready(); };
  if (timeout == std::chrono::nanoseconds::max()) {
    cv.wait(lock, done);
  } else if (!cv.wait_for(lock, timeout, done)) {
    ++*timeouts;
    return WaitStatus::kTimeout;
  }
  return cancelled_ ? WaitStatus::kCancelled : WaitStatus::kOk;
}

void RateLimiter::WakeAll() {
  insert_cv_.notify_all();
  sample_cv_.notify_all();
}

}  // namespace socnav::replay
