#pragma once
// Which policy versions socnav-replay may store (DESIGN.md §3): a PolicyWeights subscriber that
// reads only the version of each sample (no LibTorch), so steps and imagined items that claim a
// version the learner never published are dropped as malformed. For a short grace after start a
// version not seen yet waits for the weights: a restarted replay gets the actors' resent batches
// and the learner's (transient-local, much larger) weights sample at about the same time.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>

#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_types.h"
#include "common/thread_annotations.h"

namespace socnav::replay {

class PolicyVersionWatch {
 public:
  // A PolicyWeights reader (qos::Weights, so the newest version arrives at once) on
  // `participant`, which must outlive this; throws common::dds::DdsError.
  PolicyVersionWatch(const common::dds::Participant& participant,
                     std::chrono::nanoseconds startup_grace = std::chrono::seconds(3));

  // Whether `version` is 0 or at most the newest version published so far; a version above the
  // newest seen first takes the weights that have arrived since and, within the startup grace,
  // waits for more until it ends (thread-safe).
  bool Known(uint64_t version);

  // The newest version seen after taking the weights that have arrived (0: none yet).
  uint64_t Newest();

  // Known as a DdsReplayServerOptions::known_policy_version; this must outlive its use.
  std::function<bool(uint64_t)> Predicate();

 private:
  void TakeArrived() SOCNAV_EXCLUDES(take_mu_);
  void TakeArrivedLocked() SOCNAV_REQUIRES(take_mu_);

  common::dds::Topic<wire::PolicyWeights> topic_;
  common::dds::Reader<wire::PolicyWeights> reader_ SOCNAV_GUARDED_BY(take_mu_);
  std::chrono::steady_clock::time_point grace_end_;
  common::Mutex take_mu_;  // serializes the takes from reader_
  std::atomic<uint64_t> newest_{0};
};

}  // namespace socnav::replay
