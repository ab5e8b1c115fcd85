#pragma once
// Polling with a deadline, for tests that wait on other threads or processes, and a time budget
// shared by a test's waits so that their worst cases add up to less than its ctest timeout.

#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>

namespace socnav::test_support {

// Polls `done` every 20 ms until it holds or `timeout` passes; whether it held.
inline bool WaitUntil(const std::function<bool()>& done,
                      std::chrono::nanoseconds timeout = std::chrono::seconds(60)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

// One budget for every wait of a test: each wait takes at most what is left of it, so however
// slow the run, the waits together end within `total` of the budget's start.
class WaitBudget {
 public:
  explicit WaitBudget(std::chrono::nanoseconds total)
      : end_(std::chrono::steady_clock::now() + total) {}

  // What is left of the budget, at most `cap` (zero once it is spent).
  std::chrono::nanoseconds Left(
      std::chrono::nanoseconds cap = std::chrono::nanoseconds::max()) const {
    const auto left = end_ - std::chrono::steady_clock::now();
    return std::clamp<std::chrono::nanoseconds>(left, std::chrono::nanoseconds::zero(), cap);
  }

 private:
  std::chrono::steady_clock::time_point end_;
};

}  // namespace socnav::test_support
