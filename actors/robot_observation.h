#pragma once
// The robot's policy state, built as the actors build theirs: the newest scans with their
// odometry poses through sim::MakeEncoder(cfg), velocity and goal normalized by
// sim/state_normalization.h, laid out as a PolicyBatch of one.

#include <cstddef>
#include <deque>
#include <memory>

#include "actors/actor_loop.h"
#include "actors/robot_driver.h"
#include "idl/config.pb.h"
#include "sim/encoders.h"
#include "sim/kinematics.h"

namespace socnav::actors {

class RobotObservation {
 public:
  // An empty history for cfg's encoder and velocity limits.
  explicit RobotObservation(const config::Config& cfg);

  // Adds one tick's readings as the newest frame and encodes the state into batch().
  void Push(const RobotSensors& sensors);

  // Forgets the scan history (the next Push starts a new episode's stack).
  void Clear() { history_.clear(); }

  // The state of the last Push, a batch of one.
  const PolicyBatch& batch() const { return batch_; }

 private:
  sim::VelocityLimits limits_;
  std::unique_ptr<sim::ObservationEncoder> encoder_;
  std::size_t frames_;
  std::deque<sim::ScanFrame> history_;
  PolicyBatch batch_;
};

}  // namespace socnav::actors
