#include "learner/batch_assembly.h"

#include <functional>
#include <numeric>
#include <stdexcept>
#include <string>

#include "sim/state_normalization.h"

namespace socnav::learner {
namespace {

// Writes `n` bytes of 0/1 as floats.
void BytesToFloats(const uint8_t* bytes, std::size_t n, float* out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = bytes[i] != 0 ? 1.0f : 0.0f;
}

void Put2(const std::array<float, 2>& v, float* out) {
  out[0] = v[0];
  out[1] = v[1];
}

}  // namespace

BatchAssembler::BatchAssembler(const config::Config& cfg)
    : laser_(cfg.laser()),
      limits_(sim::LimitsFromConfig(cfg.sim())),
      encoder_(sim::MakeEncoder(cfg)),
      map_encoder_(dynamic_cast<const sim::ObstacleMapEncoder*>(encoder_.get())),
      obs_shape_(encoder_->shape()),
      shape_{cfg.map().frames(), cfg.map().rows(), cfg.map().cols()} {
  if (encoder_->frames() > cfg.map().frames()) {
    throw std::invalid_argument(
        "learner: the encoder reads " + std::to_string(encoder_->frames()) +
        " frames but a replay sample holds map.frames = " + std::to_string(cfg.map().frames()) +
        " of history; set encoder.raw_frames <= map.frames");
  }
}

Td3Batch BatchAssembler::Assemble(
    const std::vector<replay::TransitionSample>& real,
    const std::vector<replay::ImaginedTransitionData>& imagined) const {
  const auto b = static_cast<int64_t>(real.size() + imagined.size());
  if (b == 0) throw std::invalid_argument("BatchAssembler: an empty batch");
  const bool map = map_encoder_ != nullptr;
  if (!map && !imagined.empty()) {
    throw std::invalid_argument(
        "BatchAssembler: " + std::to_string(imagined.size()) +
        " imagined items with a non-map encoder (the world model imagines obstacle-map stacks "
        "only; model-free baselines train with mbpo.real_ratio 1)");
  }
  const auto voxels = static_cast<std::size_t>(std::accumulate(
      obs_shape_.begin(), obs_shape_.end(), int64_t{1}, std::multiplies<int64_t>()));
  std::vector<int64_t> laser_shape{b};
  laser_shape.insert(laser_shape.end(), obs_shape_.begin(), obs_shape_.end());
  Td3Batch batch;
  batch.state.laser = torch::empty(laser_shape, torch::kFloat);
  batch.next_state.laser = torch::empty(laser_shape, torch::kFloat);
  batch.state.velocity = torch::empty({b, 2}, torch::kFloat);
  batch.state.goal = torch::empty({b, 2}, torch::kFloat);
  batch.next_state.velocity = torch::empty({b, 2}, torch::kFloat);
  batch.next_state.goal = torch::empty({b, 2}, torch::kFloat);
  batch.action = torch::empty({b, 2}, torch::kFloat);
  batch.reward = torch::empty({b, 1}, torch::kFloat);
  batch.done = torch::empty({b, 1}, torch::kFloat);

  float* laser = batch.state.laser.data_ptr<float>();
  float* next_laser = batch.next_state.laser.data_ptr<float>();
  float* velocity = batch.state.velocity.data_ptr<float>();
  float* goal = batch.state.goal.data_ptr<float>();
  float* next_velocity = batch.next_state.velocity.data_ptr<float>();
  float* next_goal = batch.next_state.goal.data_ptr<float>();
  float* action = batch.action.data_ptr<float>();
  float* reward = batch.reward.data_ptr<float>();
  float* done = batch.done.data_ptr<float>();

  std::vector<uint8_t> obs(map ? voxels : 0), next(map ? voxels : 0);
  std::size_t i = 0;
  for (const replay::TransitionSample& s : real) {
    if (map) {
      replay::RebuildStacks(s, *map_encoder_, laser_, obs.data(), next.data());
      BytesToFloats(obs.data(), voxels, laser + i * voxels);
      BytesToFloats(next.data(), voxels, next_laser + i * voxels);
    } else {
      replay::RebuildObservations(s, *encoder_, laser_, laser + i * voxels,
                                  next_laser + i * voxels);
    }
    Put2(sim::NormalizeVelocity({s.obs_velocity[0], s.obs_velocity[1]}, limits_), velocity + 2 * i);
    Put2(sim::NormalizeGoal({s.obs_goal[0], s.obs_goal[1]}), goal + 2 * i);
    Put2(sim::NormalizeVelocity({s.next_velocity[0], s.next_velocity[1]}, limits_),
         next_velocity + 2 * i);
    Put2(sim::NormalizeGoal({s.next_goal[0], s.next_goal[1]}), next_goal + 2 * i);
    Put2(s.action, action + 2 * i);
    reward[i] = s.reward;
    done[i] = s.terminal ? 1.0f : 0.0f;
    ++i;
  }
  for (const replay::ImaginedTransitionData& m : imagined) {
    if (m.stack.size() != voxels || m.next_stack.size() != voxels) {
      throw std::invalid_argument("BatchAssembler: an imagined stack of the wrong size");
    }
    BytesToFloats(m.stack.data(), voxels, laser + i * voxels);
    BytesToFloats(m.next_stack.data(), voxels, next_laser + i * voxels);
    Put2(m.velocity, velocity + 2 * i);
    Put2(m.goal, goal + 2 * i);
    Put2(m.next_velocity, next_velocity + 2 * i);
    Put2(m.next_goal, next_goal + 2 * i);
    Put2(m.action, action + 2 * i);
    reward[i] = m.reward;
    done[i] = m.terminal ? 1.0f : 0.0f;
    ++i;
  }
  batch.imagined_rows = static_cast<int64_t>(imagined.size());
  return batch;
}

}  // namespace socnav::learner
