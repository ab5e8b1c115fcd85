#pragma once
// Td3Batches from what the replay serves: real transitions (obstacle-map stacks rebuilt from the
// stored scans and poses, velocity and goal normalized exactly as the actors feed the policy)
// and imagined ones (decoded map-space items, already normalized).

#include <cstdint>
#include <vector>

#include "idl/config.pb.h"
#include "learner/td3.h"
#include "replay/imagined_codec.h"
#include "replay/sample.h"
#include "sim/encoders.h"
#include "sim/kinematics.h"

namespace socnav::learner {

class BatchAssembler {
 public:
  // For cfg's map, laser and velocity limits; throws std::invalid_argument unless cfg.encoder is
  // OBSTACLE_MAP (the replay rebuilds, and the world model imagines, obstacle-map stacks only).
  explicit BatchAssembler(const config::Config& cfg);

  // A CPU batch of `real` then `imagined`, in order: laser [B, F, rows, cols] of 0/1, action,
  // reward, done = terminal (truncated steps bootstrap) and next state. Throws
  // std::invalid_argument when both are empty or a real sample's stacks cannot be rebuilt.
  Td3Batch Assemble(const std::vector<replay::TransitionSample>& real,
                    const std::vector<replay::ImaginedTransitionData>& imagined) const;

  // The stack shape imagined items must have.
  const replay::StackShape& shape() const { return shape_; }

 private:
  config::LaserConfig laser_;
  sim::VelocityLimits limits_;
  sim::ObstacleMapEncoder encoder_;
  replay::StackShape shape_;
};

}  // namespace socnav::learner
