// A deliberate thread-safety violation (a guarded member read without its lock), never built:
// `check_thread_safety.sh --expect-violation` passes only if clang reports it, which shows that
// the check can fail.

#include "common/thread_annotations.h"

namespace {

// A counter whose read forgets the lock.
class Counter {
 public:
  // Adds one, holding the lock.
  void Increment() {
    socnav::common::MutexLock lock(mu_);
    ++count_;
  }
  // Reads the count without the lock: the violation.
  int Unlocked() const { return count_; }

 private:
  mutable socnav::common::Mutex mu_;
  int count_ SOCNAV_GUARDED_BY(mu_) = 0;
};

}  // namespace

int main() {
  Counter counter;
  counter.Increment();
  return counter.Unlocked();
}
