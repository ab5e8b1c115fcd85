// RealtimeScope on this host: it either gets SCHED_FIFO and locked memory or says why not, and
// the thread and the process are as they were once it is gone.

#include "common/process/realtime.h"

#include <gtest/gtest.h>
#include <sched.h>

#include <stdexcept>
#include <string>
#include <thread>

namespace socnav::common::process {
namespace {

int Policy() { return sched_getscheduler(0) & ~SCHED_RESET_ON_FORK; }

TEST(RealtimeScope, TheThreadRunsWhatTheOutcomeSaysAndGetsItsSchedulingBack) {
  const int before = Policy();
  {
    const RealtimeScope scope(20, true);
    const RealtimeOutcome& out = scope.outcome();
    if (out.realtime) {
      EXPECT_EQ(Policy(), SCHED_FIFO);
      sched_param param{};
      ASSERT_EQ(sched_getparam(0, &param), 0);
      EXPECT_EQ(param.sched_priority, 20);
      EXPECT_NE(out.message.find("SCHED_FIFO priority 20;"), std::string::npos) << out.message;
      // SCHED_RESET_ON_FORK: a thread started now runs time-sharing.
      int child_policy = -1;
      std::thread([&] { child_policy = Policy(); }).join();
      EXPECT_EQ(child_policy, SCHED_OTHER);
    } else {
      EXPECT_EQ(Policy(), before);
      EXPECT_NE(out.message.find("SCHED_FIFO priority 20 refused: "), std::string::npos)
          << out.message;
    }
    EXPECT_NE(out.message.find(out.memory_locked ? "memory locked as touched"
                                                 : "memory not locked: mlockall refused: "),
              std::string::npos)
        << out.message;
  }
  EXPECT_EQ(Policy(), before);
}

TEST(RealtimeScope, PriorityZeroAndNoLockingLeaveEverythingAlone) {
  const int before = Policy();
  const RealtimeScope scope(0, false);
  EXPECT_FALSE(scope.outcome().realtime);
  EXPECT_FALSE(scope.outcome().memory_locked);
  EXPECT_EQ(scope.outcome().message,
            "control thread time-sharing (robot.realtime_priority 0); memory not locked "
            "(robot.lock_memory false)");
  EXPECT_EQ(Policy(), before);
}

TEST(RealtimeScope, APriorityAbove99IsRefused) {
  EXPECT_THROW(RealtimeScope(100, false), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::common::process
