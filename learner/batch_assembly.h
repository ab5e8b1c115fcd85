#pragma once
// Td3Batches from what the replay serves: real transitions (observations rebuilt from the stored
// scans and poses with the configured encoder, velocity and goal normalized exactly as the
// actors feed the policy) and imagined ones (decoded obstacle-map items, already normalized).

#include <cstdint>
#include <memory>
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
  // For cfg's encoder (sim::MakeEncoder), laser and velocity limits; throws
  // std::invalid_argument when the encoder reads more frames than a replay sample holds
  // (encoder.raw_frames > map.frames with RAW_SCANS).
  explicit BatchAssembler(const config::Config& cfg);

  // A CPU batch of `real` then `imagined`, in order: laser [B, encoder shape] (0/1 maps for
  // OBSTACLE_MAP, through the fast binary path), action, reward, done = terminal (truncated
  // steps bootstrap) and next state. Throws std::invalid_argument when both are empty, a real
  // sample's observations cannot be rebuilt, or imagined items come with a non-map encoder.
  Td3Batch Assemble(const std::vector<replay::TransitionSample>& real,
                    const std::vector<replay::ImaginedTransitionData>& imagined) const;

  // The stack shape imagined items must have (obstacle maps; only OBSTACLE_MAP takes them).
  const replay::StackShape& shape() const { return shape_; }

 private:
  config::LaserConfig laser_;
  sim::VelocityLimits limits_;
  std::shared_ptr<const sim::ObservationEncoder> encoder_;  // sim::MakeEncoder(cfg)
  // encoder_ itself for OBSTACLE_MAP (the binary path), else null.
  const sim::ObstacleMapEncoder* map_encoder_;
  std::vector<int64_t> obs_shape_;  // encoder_->shape()
  replay::StackShape shape_;
};

}  // namespace socnav::learner
