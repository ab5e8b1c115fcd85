#include "common/process/realtime.h"

#include <fmt/format.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace socnav::common::process {
namespace {

// What to change when `call` failed with `error`.
std::string Remedy(const char* call, int error) {
  if (error == EPERM && std::strcmp(call, "sched_setscheduler") == 0) {
    return " (needs CAP_SYS_NICE or RLIMIT_RTPRIO: `ulimit -r 99`, systemd LimitRTPRIO=99, "
           "or docker --cap-add SYS_NICE)";
  }
  if ((error == ENOMEM || error == EPERM) && std::strcmp(call, "mlockall") == 0) {
    return " (needs CAP_IPC_LOCK or RLIMIT_MEMLOCK: `ulimit -l unlimited`, systemd "
           "LimitMEMLOCK=infinity)";
  }
  return "";
}

}  // namespace

RealtimeScope::RealtimeScope(uint32_t priority, bool lock_memory) {
  if (priority > 99) {
    throw std::invalid_argument(
        fmt::format("real-time priority {} is above 99, SCHED_FIFO's highest", priority));
  }
  RealtimeOutcome& out = outcome_;
  previous_policy_ = sched_getscheduler(0) & ~SCHED_RESET_ON_FORK;
  sched_param previous{};
  if (sched_getparam(0, &previous) == 0) previous_priority_ = previous.sched_priority;
  std::string scheduling = "time-sharing (robot.realtime_priority 0)";
  if (priority > 0) {
    sched_param param{};
    param.sched_priority = static_cast<int>(priority);
    if (sched_setscheduler(0, SCHED_FIFO | SCHED_RESET_ON_FORK, &param) == 0) {
      out.realtime = true;
      scheduling = fmt::format("SCHED_FIFO priority {}", priority);
    } else {
      const int error = errno;
      scheduling = fmt::format("time-sharing: SCHED_FIFO priority {} refused: {}{}", priority,
                               std::strerror(error), Remedy("sched_setscheduler", error));
    }
  }
  std::string memory = "not locked (robot.lock_memory false)";
  if (lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0) {
      out.memory_locked = true;
      memory = "locked as touched";
    } else {
      const int error = errno;
      memory = fmt::format("not locked: mlockall refused: {}{}", std::strerror(error),
                           Remedy("mlockall", error));
    }
  }
  out.message = fmt::format("control thread {}; memory {}", scheduling, memory);
}

RealtimeScope::~RealtimeScope() {
  if (outcome_.realtime) {
    sched_param param{};
    param.sched_priority = previous_priority_;
    sched_setscheduler(0, previous_policy_ < 0 ? SCHED_OTHER : previous_policy_, &param);
  }
  if (outcome_.memory_locked) munlockall();
}

}  // namespace socnav::common::process
