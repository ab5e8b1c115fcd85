#pragma once
// The robot's control step, DDS-free: each tick takes the standby policy if one waits (the only
// place the running policy changes), reads the driver's sensors, encodes them as the actors do,
// runs the policy without exploration noise and applies the command; a finished episode is
// reset. Until the first policy arrives the robot is commanded to stand still. Each phase of a
// tick is timed, so that a missed deadline can be traced to sensing, the policy or the driver.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "actors/actor_loop.h"
#include "actors/robot_driver.h"
#include "actors/robot_observation.h"
#include "common/thread_annotations.h"
#include "idl/config.pb.h"
#include "sim/kinematics.h"

namespace socnav::actors {

// A policy swapped in at the start of a tick (steady-clock nanoseconds).
struct RobotSwap {
  uint64_t version = 0;
  int64_t received_ns = 0;  // when its weights sample was taken from DDS
  int64_t swapped_ns = 0;   // when the tick put it in charge
};

struct RobotCounters {
  uint64_t ticks = 0;
  uint64_t episodes = 0;            // finished episodes (each followed by a reset)
  uint64_t swaps = 0;               // policies put in charge
  uint64_t policy_version = 0;      // of the policy in charge (0: none yet, standing still)
  double last_swap_latency_ms = 0;  // weights sample received -> swapped in
  double max_swap_latency_ms = 0;
  // Milliseconds summed over all ticks, per phase: reading the driver and encoding the state;
  // the policy's forward pass (ticks with a policy in charge only); applying the command (a
  // simulated world steps here) and any episode reset.
  double sense_ms_total = 0;
  double policy_ms_total = 0;
  double actuate_ms_total = 0;
  // The worst single tick of each phase.
  double max_sense_ms = 0;
  double max_policy_ms = 0;  // the slowest forward pass
  double max_actuate_ms = 0;
};

class RobotController {
 public:
  // Drives `driver` (not null) for `cfg`'s encoder and velocity limits, with no policy yet;
  // throws std::invalid_argument on a null driver.
  RobotController(const config::Config& cfg, std::unique_ptr<RobotDriver> driver);

  // Runs `policy` (not null; its weights taken from DDS at steady `received_ns`) once on a blank
  // state on the calling thread, so that its first tick in charge pays none of a new network's
  // one-off costs, then puts it in the standby slot, replacing one no tick has taken yet.
  // Thread-safe.
  void Offer(std::shared_ptr<Policy> policy, int64_t received_ns);

  // One control tick; returns the swap made at its start, if any. Control thread only.
  std::optional<RobotSwap> Tick();

  // A snapshot of the counters (thread-safe).
  RobotCounters counters() const;

 private:
  struct Standby {
    std::shared_ptr<Policy> policy;
    int64_t received_ns = 0;
  };

  // Puts the standby policy in charge if there is one.
  std::optional<RobotSwap> TakeStandby() SOCNAV_EXCLUDES(standby_mu_);

  std::unique_ptr<RobotDriver> driver_;
  sim::VelocityLimits limits_;
  RobotObservation observation_;
  const PolicyBatch blank_;         // an all-zero state of the encoder's shape (warm-up runs)
  std::shared_ptr<Policy> policy_;  // control thread only

  common::Mutex standby_mu_;
  Standby standby_ SOCNAV_GUARDED_BY(standby_mu_);

  std::atomic<uint64_t> ticks_{0}, episodes_{0}, swaps_{0}, policy_version_{0};
  std::atomic<double> last_swap_ms_{0.0}, max_swap_ms_{0.0};
  // Written by the control thread only.
  std::atomic<double> sense_ms_{0.0}, policy_ms_{0.0}, actuate_ms_{0.0};
  std::atomic<double> max_sense_ms_{0.0}, max_policy_ms_{0.0}, max_actuate_ms_{0.0};
};

}  // namespace socnav::actors
