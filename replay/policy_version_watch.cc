#include "replay/policy_version_watch.h"

#include <algorithm>

#include "common/dds/qos.h"

namespace socnav::replay {

PolicyVersionWatch::PolicyVersionWatch(const common::dds::Participant& participant,
                                       std::chrono::nanoseconds startup_grace)
    : topic_(participant),
      reader_(participant, topic_, common::dds::qos::Weights()),
      grace_end_(std::chrono::steady_clock::now() + startup_grace) {}

bool PolicyVersionWatch::Known(uint64_t version) {
  if (version <= newest_.load()) return true;
  TakeArrived();
  while (version > newest_.load()) {
    const auto left = grace_end_ - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds::zero()) return false;
    common::MutexLock lock(take_mu_);
    if (reader_.WaitForData(left)) TakeArrivedLocked();
  }
  return true;
}

uint64_t PolicyVersionWatch::Newest() {
  TakeArrived();
  return newest_.load();
}

std::function<bool(uint64_t)> PolicyVersionWatch::Predicate() {
  return [this](uint64_t version) { return Known(version); };
}

void PolicyVersionWatch::TakeArrived() {
  common::MutexLock lock(take_mu_);
  TakeArrivedLocked();
}

void PolicyVersionWatch::TakeArrivedLocked() {
  for (;;) {
    const auto loan = reader_.TakeLoan(4);
    if (loan.size() == 0) return;
    for (std::size_t i = 0; i < loan.size(); ++i) {
      if (loan.valid(i)) newest_.store(std::max(newest_.load(), loan[i].version));
    }
  }
}

}  // namespace socnav::replay
