#pragma once
// TD3 (Fujimoto et al. 2018): twin critics with a min target, target policy smoothing, delayed
// actor and target updates, soft target updates, gradient-norm clipping and a NaN/Inf guard;
// optionally an L2 penalty on the actor's pre-tanh outputs (Td3Config.actor_preactivation_penalty).
// Generic over the networks: any common::nn::ActorNet / common::nn::CriticNet made by the
// factories.

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

#include "common/nn/policy_net.h"
#include "idl/config.pb.h"
#include "learner/flat_parameters.h"

namespace socnav::learner {

using ActorFactory = std::function<std::shared_ptr<common::nn::ActorNet>()>;
using CriticFactory = std::function<std::shared_ptr<common::nn::CriticNet>()>;

// B transitions. `done` is 1 only for terminal steps (arrival, collision: no bootstrap) and 0
// for every other step, time-limit truncation included (bootstrap from next_state).
struct Td3Batch {
  common::nn::PolicyInput state;
  torch::Tensor action;  // [B, A] in [-1, 1]
  torch::Tensor reward;  // [B, 1]
  torch::Tensor done;    // [B, 1], 0 or 1
  common::nn::PolicyInput next_state;
  int64_t imagined_rows = 0;  // the last imagined_rows of the B rows came from the world model
};

// Mean Q1(s, a) and mean |Q1(s, a) - target| over one kind of rows of a batch.
struct QFit {
  double mean_q = 0.0;
  double mean_abs_td_error = 0.0;
};

// |u| beyond which tanh(u) is within 0.5 % of +-1 and passes back under 1 % of the gradient.
inline constexpr double kSaturatedPreactivation = 3.0;

// Share of the entries of the pre-tanh outputs `u` with |u| > kSaturatedPreactivation.
double SaturatedFraction(const torch::Tensor& u);

// What one Update did.
struct Td3UpdateStats {
  double critic_loss = 0.0;          // sum of both critics' MSE (before the step)
  std::optional<double> actor_loss;  // -mean Q1(s, pi(s)), set when the actor was updated
  // Share of the actor's pre-tanh outputs with |u| > kSaturatedPreactivation, set with actor_loss.
  std::optional<double> actor_saturation;
  double mean_q = 0.0;                 // mean Q1(s, a) over the batch
  std::optional<QFit> real, imagined;  // over the real and the imagined rows, where there are any
  bool skipped = false;                // a loss or gradient was non-finite; that step not applied
  uint64_t skipped_total = 0;          // updates with a skipped step so far
  uint64_t updates_total = 0;          // applied critic updates so far
};

class Td3 {
 public:
  // Builds actor, twin critics and their targets (copies of the online networks) with the
  // factories, on `device`; the factories must build identically shaped networks each call.
  Td3(const config::Td3Config& cfg, const ActorFactory& make_actor,
      const CriticFactory& make_critic, torch::Device device);

  // One TD3 update on `batch` (moved to the device). Every policy_delay-th applied critic update
  // also updates the actor and soft-updates all targets. Throws std::invalid_argument on shapes
  // other than reward/done [B, 1], action [B, A], Q [B, 1].
  Td3UpdateStats Update(const Td3Batch& batch);

  // The critics' regression target r + gamma (1 - done) min_i Q'_i(s', a'), a' = clip(pi'(s') +
  // clip(eps, +-target_noise_clip), -1, 1), eps ~ N(0, target_noise); [B, 1], no graph.
  torch::Tensor Target(const Td3Batch& batch);

  // The online actor (what actors run, what gets published).
  const std::shared_ptr<common::nn::ActorNet>& actor() const { return actor_; }
  // Online critic i in {0, 1}.
  const std::shared_ptr<common::nn::CriticNet>& critic(int i) const { return critics_.at(i); }
  // Target actor.
  const std::shared_ptr<common::nn::ActorNet>& target_actor() const { return target_actor_; }
  // Target critic i in {0, 1}.
  const std::shared_ptr<common::nn::CriticNet>& target_critic(int i) const {
    return target_critics_.at(i);
  }
  // Applied critic updates so far.
  uint64_t updates() const { return updates_; }
  // Updates with a skipped (non-finite) step so far.
  uint64_t skipped() const { return skipped_; }
  // The actor's Adam optimizer (checkpoints save and restore it).
  torch::optim::Adam& actor_optimizer() const { return *actor_opt_; }
  // The twin critics' Adam optimizer (checkpoints save and restore it).
  torch::optim::Adam& critic_optimizer() const { return *critic_opt_; }
  // Sets the counters restored from a checkpoint, so the policy delay continues in phase.
  void RestoreCounters(uint64_t updates, uint64_t skipped) {
    updates_ = updates;
    skipped_ = skipped;
  }

 private:
  // Gradients of `loss` for `params` only; clips; steps `adam`. False (nothing applied) if the
  // loss or any gradient is non-finite.
  bool Step(const torch::Tensor& loss, FlatParameters& params, FlatAdam& adam);

  config::Td3Config cfg_;
  torch::Device device_;
  std::shared_ptr<common::nn::ActorNet> actor_, target_actor_;
  std::array<std::shared_ptr<common::nn::CriticNet>, 2> critics_, target_critics_;
  // Online and target parameters as flat buffers (the twin critics' in one, critic 0 first), so
  // that clipping, Adam and the soft updates are a few operators each.
  std::unique_ptr<FlatParameters> actor_params_, critic_params_;
  std::unique_ptr<FlatParameters> target_actor_params_, target_critic_params_;
  std::unique_ptr<torch::optim::Adam> actor_opt_, critic_opt_;
  std::unique_ptr<FlatAdam> actor_adam_, critic_adam_;
  uint64_t updates_ = 0;
  uint64_t skipped_ = 0;
};

// target <- source for every parameter and buffer (same architecture).
void HardUpdate(torch::nn::Module& target, const torch::nn::Module& source);

// Throws std::invalid_argument naming `what` unless `t` has exactly the sizes `expected`.
void CheckShape(const torch::Tensor& t, torch::IntArrayRef expected, const char* what);

}  // namespace socnav::learner
