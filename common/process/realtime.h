#pragma once
// Real-time settings for a control thread (DDS-free): the SCHED_FIFO class for the calling thread
// only, and mlockall for the process. Each is best effort: where the host refuses it (no
// CAP_SYS_NICE or RLIMIT_RTPRIO; RLIMIT_MEMLOCK), the outcome says why and what to change.

#include <cstdint>
#include <string>

namespace socnav::common::process {

struct RealtimeOutcome {
  bool realtime = false;       // the calling thread runs SCHED_FIFO at the priority asked for
  bool memory_locked = false;  // mlockall succeeded
  std::string message;         // one line saying what was done and what was refused, and why
};

// The real-time settings of the thread that made it, for its lifetime; made and destroyed on the
// same thread, which gets its earlier scheduling back (and the process its pages unlocked).
class RealtimeScope {
 public:
  // Puts the calling thread in SCHED_FIFO at `priority` (1-99; 0: leaves it time-sharing) with
  // SCHED_RESET_ON_FORK, so that threads it starts later run time-sharing; and, when
  // `lock_memory`, locks the process's pages as they are touched (mlockall MCL_CURRENT |
  // MCL_FUTURE | MCL_ONFAULT). Throws std::invalid_argument on a priority above 99.
  RealtimeScope(uint32_t priority, bool lock_memory);
  ~RealtimeScope();
  RealtimeScope(const RealtimeScope&) = delete;
  RealtimeScope& operator=(const RealtimeScope&) = delete;

  const RealtimeOutcome& outcome() const { return outcome_; }

 private:
  RealtimeOutcome outcome_;
  int previous_policy_ = 0;
  int previous_priority_ = 0;
};

}  // namespace socnav::common::process
