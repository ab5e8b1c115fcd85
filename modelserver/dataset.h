#pragma once
// Env samples of the replay (replay::TransitionSample: scans, poses, raw velocity and goal) as
// the world model's training rows and rollout start states: both obstacle-map stacks rebuilt by
// replay::RebuildStacks with the sim's ObstacleMapEncoder, velocity and goal normalized as the
// actors feed the policy (sim/state_normalization.h).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "idl/config.pb.h"
#include "modelserver/ensemble.h"
#include "modelserver/rollout.h"
#include "replay/sample.h"
#include "sim/encoders.h"
#include "sim/kinematics.h"

namespace socnav::modelserver {

// One training's gathered env samples: the first `dataset_size` to train on, and those after them
// whose replay key is not among them, to measure the new model on.
struct GatheredSamples {
  std::vector<replay::TransitionSample> train;
  std::vector<replay::TransitionSample> fresh;
};

// Splits `samples` in arrival order into GatheredSamples (fewer than dataset_size: all train).
GatheredSamples SplitGathered(std::vector<replay::TransitionSample> samples,
                              std::size_t dataset_size);

class DatasetBuilder {
 public:
  // Stacks of cfg.map from scans of cfg.laser; throws std::invalid_argument unless
  // cfg.encoder().kind() is OBSTACLE_MAP (the world model predicts obstacle maps).
  explicit DatasetBuilder(const config::Config& cfg);

  // One row per sample: the obs stack, normalized obs velocity and goal, action and reward,
  // and next_map = the newest frame of the rebuilt next stack. Throws std::invalid_argument
  // naming the sample when its scans do not fit the laser.
  TransitionDataset Build(const std::vector<replay::TransitionSample>& samples) const;

  // The samples' obs states (stack, normalized velocity and goal) as rollout start states.
  StartStates Starts(const std::vector<replay::TransitionSample>& samples) const;

 private:
  config::LaserConfig laser_;
  sim::ObstacleMapEncoder encoder_;
  sim::VelocityLimits limits_;
  int64_t frames_;
  int64_t rows_;
  int64_t cols_;
};

}  // namespace socnav::modelserver
