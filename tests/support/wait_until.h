#pragma once
// Polling with a deadline, for tests that wait on other threads or processes.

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

}  // namespace socnav::test_support
