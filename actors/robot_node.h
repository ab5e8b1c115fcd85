#pragma once
// socnav-robot's DDS side around RobotController: a fixed-rate control loop at robot.rate_hz
// that counts ticks ending after their deadline, PolicyWeights taken by a WeightsReceiver into
// the controller's standby slot (swapped in at the start of a tick only; a bad blob is logged
// and rejected while the old policy keeps driving), and Stats about once a second, with the
// mean time per tick of each phase (sense, policy, actuate) so that misses can be explained.
// Optionally it starts on a policy read from a checkpoint file, until newer weights arrive.
// The control thread runs SCHED_FIFO with the process's memory locked where the host permits
// (robot.realtime_priority, robot.lock_memory; the log says what was refused); the weights
// loader thread runs niced below it.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "actors/robot_controller.h"
#include "actors/robot_driver.h"
#include "common/dds/participant.h"
#include "common/dds/stats_publisher.h"
#include "common/dds/topic.h"
#include "common/dds/writer.h"
#include "common/nn/policy_net.h"
#include "idl/config.pb.h"

namespace socnav::common::weights {
class WeightsReceiver;
}  // namespace socnav::common::weights

namespace socnav::actors {

struct RobotNodeOptions {
  std::string process = "robot";  // the Stats key and log prefix
  std::chrono::nanoseconds stats_period = std::chrono::seconds(1);
  std::function<void(const RobotSwap&)> on_swap;  // called on the control thread after a swap
  // When set, offered before the weights receiver starts: the first tick puts it in charge unless
  // DDS weights replaced it first; any weights received later replace it.
  std::shared_ptr<common::nn::PolicyActor> initial_policy;
  uint64_t initial_version = 0;  // initial_policy's version
};

// A policy read from a file: the actor network and the version of its bundle.
struct CheckpointPolicy {
  std::shared_ptr<common::nn::PolicyActor> actor;  // on cfg.compute().device()
  uint64_t version = 0;  // a learner checkpoint's: the policy version of its actor
};

// The actor entry of the bundle file at `path` (a learner checkpoint such as best.bundle, or any
// bundle with an "actor" entry) restored into cfg's actor network, the file read as receivers read
// weights (signed by the learner's key when cfg names one). Throws common::weights::BundleError
// naming the path and what is wrong (unreadable, unsigned, no actor entry, other networks).
CheckpointPolicy ReadCheckpointPolicy(const config::Config& cfg, const std::string& path);

struct RobotNodeCounters {
  RobotCounters control;
  uint64_t missed_deadlines = 0;  // ticks whose work ended after their deadline
  double max_tick_ms = 0.0;       // the longest tick's work
  double max_wake_late_ms = 0.0;  // the latest a tick started after its release time
  bool realtime = false;          // the control thread ran SCHED_FIFO (robot.realtime_priority)
  bool memory_locked = false;     // mlockall took (robot.lock_memory)
  uint64_t weights_rejected = 0;  // bad checksum, architecture or bundle; the old policy kept
  uint64_t weights_stale = 0;     // versions not newer than the newest accepted
};

class RobotNode {
 public:
  // Joins `domain` (which must outlive this) with a participant of its own, starts the weights
  // receiver and drives `driver` (not null); throws common::dds::DdsError or
  // std::invalid_argument.
  RobotNode(const config::Config& cfg, std::unique_ptr<RobotDriver> driver,
            const common::dds::Domain& domain, RobotNodeOptions options = {});
  // Stops the weights receiver (joining its thread) before the controller goes.
  ~RobotNode();
  RobotNode(const RobotNode&) = delete;
  RobotNode& operator=(const RobotNode&) = delete;

  // Ticks at robot.rate_hz on the calling thread, real-time for the call where the host permits,
  // until `stop` is set or `duration` has passed (0: no limit); a tick that overruns is followed
  // at once by the next. Publishes Stats every stats_period and at the end.
  void Run(const std::atomic<bool>& stop, std::chrono::nanoseconds duration);

  // A snapshot of the counters (thread-safe).
  RobotNodeCounters counters() const;

 private:
  void PublishStats();

  config::Config cfg_;
  RobotNodeOptions options_;
  common::dds::Participant participant_;
  common::dds::StatsPublisher stats_;
  RobotController controller_;
  std::unique_ptr<common::weights::WeightsReceiver>
      weights_;  // after controller_: it offers into it

  std::atomic<uint64_t> missed_{0};
  std::atomic<double> max_tick_ms_{0.0};
  std::atomic<double> max_wake_late_ms_{0.0};
  std::atomic<bool> realtime_{false};
  std::atomic<bool> memory_locked_{false};
  std::chrono::steady_clock::time_point last_stats_;
};

}  // namespace socnav::actors
