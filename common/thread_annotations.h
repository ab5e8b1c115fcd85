#pragma once
// Clang's thread-safety annotations (https://clang.llvm.org/docs/ThreadSafetyAnalysis.html) and
// an annotated mutex, so that `clang++ -Wthread-safety` checks which lock guards which member
// (tests/thread_safety/check_thread_safety.sh runs it). The macros are empty for other
// compilers. Annotate a guarded member `T x_ SOCNAV_GUARDED_BY(mu_);`, a helper that needs the
// lock `void F() SOCNAV_REQUIRES(mu_);`, one that takes it `void G() SOCNAV_EXCLUDES(mu_);`, and
// a condition-variable predicate or callback that runs under the lock
// `[this]() SOCNAV_REQUIRES(mu_) { ... }`.

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <utility>

#if defined(__clang__)
#define SOCNAV_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define SOCNAV_THREAD_ANNOTATION(x)
#endif

// A class that is a lock (Mutex).
#define SOCNAV_CAPABILITY(x) SOCNAV_THREAD_ANNOTATION(capability(x))
// An RAII class that holds a lock for its lifetime (MutexLock).
#define SOCNAV_SCOPED_CAPABILITY SOCNAV_THREAD_ANNOTATION(scoped_lockable)
// A member read or written only with the lock held.
#define SOCNAV_GUARDED_BY(x) SOCNAV_THREAD_ANNOTATION(guarded_by(x))
// A pointer member whose pointee is read or written only with the lock held.
#define SOCNAV_PT_GUARDED_BY(x) SOCNAV_THREAD_ANNOTATION(pt_guarded_by(x))
// A function that takes the lock(s) and returns holding them.
#define SOCNAV_ACQUIRE(...) SOCNAV_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
// A function that takes the lock(s) when it returns its first argument (true or false).
#define SOCNAV_TRY_ACQUIRE(...) SOCNAV_THREAD_ANNOTATION(try_acquire_capability(__VA_ARGS__))
// A function that releases the lock(s) it was called with.
#define SOCNAV_RELEASE(...) SOCNAV_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
// A function called with the lock(s) held, which it keeps.
#define SOCNAV_REQUIRES(...) SOCNAV_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
// A function called without the lock(s) (it takes them itself).
#define SOCNAV_EXCLUDES(...) SOCNAV_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
// A function returning a reference to the lock `x`.
#define SOCNAV_RETURN_CAPABILITY(x) SOCNAV_THREAD_ANNOTATION(lock_returned(x))
// A function the analysis skips (say why where it is used).
#define SOCNAV_NO_THREAD_SAFETY_ANALYSIS SOCNAV_THREAD_ANNOTATION(no_thread_safety_analysis)

namespace socnav::common {

// A std::mutex the analysis knows as a lock; not copyable or movable.
class SOCNAV_CAPABILITY("mutex") Mutex {
 public:
  // An unlocked mutex.
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  // Blocks until this thread holds the mutex.
  void lock() SOCNAV_ACQUIRE() { mu_.lock(); }
  // Releases the mutex this thread holds.
  void unlock() SOCNAV_RELEASE() { mu_.unlock(); }
  // Takes the mutex if it is free; says whether it did.
  bool try_lock() SOCNAV_TRY_ACQUIRE(true) { return mu_.try_lock(); }

 private:
  friend class MutexLock;
  std::mutex mu_;
};

// Holds a Mutex from construction to destruction (or Unlock), as std::unique_lock does, and waits
// on std::condition_variables with it; not copyable or movable.
class SOCNAV_SCOPED_CAPABILITY MutexLock {
 public:
  // Blocks until this thread holds `mu`, which must outlive this.
  explicit MutexLock(Mutex& mu) SOCNAV_ACQUIRE(mu) : lock_(mu.mu_) {}
  // Releases the mutex if this still holds it.
  ~MutexLock() SOCNAV_RELEASE() = default;
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

  // Releases the mutex early; Lock takes it again.
  void Unlock() SOCNAV_RELEASE() { lock_.unlock(); }
  // Takes the mutex again after Unlock.
  void Lock() SOCNAV_ACQUIRE() { lock_.lock(); }

  // Blocks on `cv` (the mutex released while blocked) until `pred()`, called with the mutex
  // held, returns true, or `timeout` passes; returns `pred()`'s last result (false: timed out).
  // Annotate a lambda `pred` SOCNAV_REQUIRES(the mutex) when it reads guarded data.
  template <class Rep, class Period, class Pred>
  bool WaitFor(std::condition_variable& cv, const std::chrono::duration<Rep, Period>& timeout,
               Pred pred) {
    return cv.wait_for(lock_, timeout, std::move(pred));
  }

  // The underlying lock, for an API that takes a std::unique_lock (as a condition variable wait
  // does); it must hold the mutex again whenever that API returns.
  std::unique_lock<std::mutex>& native() { return lock_; }

 private:
  std::unique_lock<std::mutex> lock_;
};

}  // namespace socnav::common
