#pragma once
// Imagined rollouts (MBPO): from real start states, a policy acts in the learned world model
// for k steps; the transitions go to the replay's "model" table in map space (uint8 stacks).
//
// Next state of one imagined step: the frames-1 newest maps moved into the next robot frame by
// the computed ego motion (grid_sample, nearest, so they stay 0/1 like the encoder's re-drawn
// scans) followed by the predicted map binarized at 0.5; velocity and goal by kinematics.
// Terminal: arrival is exact (goal distance after the move <= sim.goal_radius_m); collision is
// "predicted reward <= r_collision / 2" when r_collision < 0. The reward criterion keeps every
// terminal consistent with its reward: a collision ends the rollout exactly when the reward
// carries the collision penalty (the real penalty is r_collision ≈ -20 against a worst
// non-collision step of about -2), which an occupancy test on the predicted map could not
// promise; it also covers contacts outside the laser's field of view that the map cannot show.

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <random>

#include "idl/config.pb.h"
#include "modelserver/ensemble.h"

namespace socnav::modelserver {

// Actions in [-1, 1] ([B, 2] float) for states: stack uint8 [B, frames, rows, cols] 0/1,
// velocity and goal float [B, 2] normalized.
using PolicyFn = std::function<torch::Tensor(
    const torch::Tensor& stack, const torch::Tensor& velocity, const torch::Tensor& goal)>;

// Start states of a batch of rollouts (uint8 stack, normalized velocity and goal).
struct StartStates {
  torch::Tensor stack;
  torch::Tensor velocity;
  torch::Tensor goal;
};

// Imagined transitions, M rows in step-major order.
struct ImaginedTransitions {
  torch::Tensor stack;          // uint8 [M, frames, rows, cols]
  torch::Tensor velocity;       // float [M, 2]
  torch::Tensor goal;           // float [M, 2]
  torch::Tensor action;         // float [M, 2]
  torch::Tensor reward;         // float [M]
  torch::Tensor next_stack;     // uint8 [M, frames, rows, cols]
  torch::Tensor next_velocity;  // float [M, 2]
  torch::Tensor next_goal;      // float [M, 2]
  torch::Tensor arrived;        // bool [M]
  torch::Tensor collided;       // bool [M]
  torch::Tensor terminal;       // bool [M]: arrived or collided
  torch::Tensor start;          // int64 [M]: the start state's row
  torch::Tensor step;           // int64 [M]: 0 for the first imagined step

  int64_t size() const { return action.defined() ? action.size(0) : 0; }
};

// MBPO's rollout length: linear from rollout_length_min at rollout_schedule_start to
// rollout_length_max at rollout_schedule_end (env steps), clamped to [min, max].
uint32_t RolloutLength(const config::MbpoConfig& mbpo, uint64_t env_steps);

// The next stack after one step: stack's frames-1 newest maps warped by `theta` (nearest) and
// the predicted map [B, 1, rows, cols] binarized at 0.5; all uint8.
torch::Tensor NextStack(const torch::Tensor& stack, const torch::Tensor& predicted_map,
                        const torch::Tensor& theta);

class Rollout {
 public:
  // Rolls `model`'s elites (it must outlive this); r_collision and the goal radius from cfg.
  Rollout(const Ensemble& model, const config::Config& cfg);

  // Rolls every start state for up to `length` steps with `policy`; a rollout stops after its
  // first terminal step. `rng` picks the elite of every sample at every step. `stop` is asked
  // before every step; true ends all rollouts there (the steps made so far are returned).
  ImaginedTransitions Run(const StartStates& start, uint32_t length, const PolicyFn& policy,
                          std::mt19937_64& rng, const StopFn& stop = {}) const;

 private:
  const Ensemble& model_;
  double goal_radius_m_;
  double r_collision_;
};

// k real consecutive steps of B agents, for multi-step prediction error.
struct MapSequence {
  torch::Tensor stack;     // uint8 [B, frames, rows, cols] at the start
  torch::Tensor velocity;  // float [B, 2] normalized, at the start
  torch::Tensor goal;      // float [B, 2] normalized, at the start
  torch::Tensor actions;   // float [B, k, 2] taken
  torch::Tensor targets;   // uint8 [B, k, rows, cols]: the newest map after each step
};

// Open-loop k-step prediction of `model` under the recorded actions, feeding its own binarized
// predictions back as NextStack does: the predicted maps [B, k, rows, cols] (probabilities).
torch::Tensor PredictMapSequence(WorldModelImpl& model, const MapSequence& seq);

// Mean squared error per step ([k]) between predictions [B, k, ...] and targets of that shape.
torch::Tensor StepwiseMse(const torch::Tensor& predictions, const torch::Tensor& targets);

}  // namespace socnav::modelserver
