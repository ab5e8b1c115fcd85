#pragma once
// The actor and twin-critic networks of the paper (DESIGN §5), shared by actors, learner, robot
// and model server: a laser trunk chosen by cfg.encoder().kind() (3D-CNN over obstacle maps,
// Conv1d over raw scans for FDMCA, Conv2d over angle-range maps for MNDS) and FC heads.

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "idl/config.pb.h"

namespace socnav::common::nn {

// One batch of policy states, each normalized to [0, 1] (sim/state_normalization.h).
struct PolicyInput {
  torch::Tensor laser;     // [B, ...LaserShape(cfg)], float in [0, 1]
  torch::Tensor velocity;  // [B, 2]
  torch::Tensor goal;      // [B, 2]

  // The same batch on `device` (no copy for tensors already there).
  PolicyInput To(const torch::Device& device) const;
};

// The per-sample laser input shape of cfg.encoder().kind() (as sim::MakeEncoder(cfg)->shape()).
std::vector<int64_t> LaserShape(const config::Config& cfg);

// A string naming the encoder kind and every layer size; weight blobs carry it so that a
// receiver rejects weights for another architecture.
std::string ArchitectureId(const config::Config& cfg);

// The seam between encoders: laser [B, ...LaserShape] -> features [B, out_features()].
class LaserTrunk : public torch::nn::Module {
 public:
  // Features of one laser batch.
  virtual torch::Tensor forward(const torch::Tensor& laser) = 0;
  // Width of the features.
  virtual int64_t out_features() const = 0;
  // Features of this trunk and of `other` (same architecture) on one laser batch: {this, other}.
  // The default runs the two one after the other; the 3D-CNN trunk runs both as one network.
  virtual std::array<torch::Tensor, 2> ForwardTwin(LaserTrunk& other, const torch::Tensor& laser);
};

// The trunk for cfg.encoder().kind() with the sizes of cfg.policy.
std::shared_ptr<LaserTrunk> MakeLaserTrunk(const config::Config& cfg);

// Conv3d(k3, pad 1) -> LeakyReLU -> MaxPool3d(pool, pool): one block of the 3D-CNN trunk.
// Parameters are `conv.weight` and `conv.bias`, as in SparseConvLeakyPool3d.
class ConvLeakyPool3dImpl : public torch::nn::Module {
 public:
  ConvLeakyPool3dImpl(int64_t in_channels, int64_t out_channels, double leaky_slope,
                      std::vector<int64_t> pool);
  // [B, in, D, H, W] -> [B, out, D / pool[0], H / pool[1], W / pool[2]].
  torch::Tensor forward(const torch::Tensor& x);
  // The LeakyReLU slope.
  double slope() const { return slope_; }
  // The pooling window (= stride).
  const std::vector<int64_t>& pool() const { return pool_; }

  torch::nn::Conv3d conv{nullptr};

 private:
  double slope_;
  std::vector<int64_t> pool_;
};
TORCH_MODULE(ConvLeakyPool3d);

// A policy pi(s) = tanh(u(s)) in [-1, 1]^A; Td3 is written against this interface.
class ActorNet : public torch::nn::Module {
 public:
  // The pre-tanh outputs u [B, A].
  virtual torch::Tensor Preactivation(const PolicyInput& state) = 0;
  // Actions tanh(Preactivation(state)) [B, A].
  torch::Tensor forward(const PolicyInput& state) { return torch::tanh(Preactivation(state)); }
};

// A state-action value Q(s, a); Td3 is written against this interface.
class CriticNet : public torch::nn::Module {
 public:
  // Values [B, 1].
  virtual torch::Tensor forward(const PolicyInput& state, const torch::Tensor& action) = 0;
  // {Q_this, Q_other}, each [B, 1], of this critic and `other` (same architecture) on one batch.
  // The default runs the two one after the other; PolicyCritic fuses their trunks.
  virtual std::array<torch::Tensor, 2> ForwardTwin(CriticNet& other, const PolicyInput& state,
                                                   const torch::Tensor& action);
};

// The paper's actor: trunk ++ FC(velocity) ++ FC(goal) -> 256 -> head_hidden -> 2, tanh.
class PolicyActor : public ActorNet {
 public:
  explicit PolicyActor(const config::Config& cfg);
  torch::Tensor Preactivation(const PolicyInput& state) override;

 private:
  std::shared_ptr<LaserTrunk> trunk_;
  torch::nn::Linear velocity_{nullptr}, goal_{nullptr};
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr}, out_{nullptr};
  double slope_;
};

// One of the paper's twin critics: its own trunk ++ FC(velocity) ++ FC(goal) ++ FC(action)
// -> 256 -> head_hidden -> 1.
class PolicyCritic : public CriticNet {
 public:
  explicit PolicyCritic(const config::Config& cfg);
  torch::Tensor forward(const PolicyInput& state, const torch::Tensor& action) override;
  std::array<torch::Tensor, 2> ForwardTwin(CriticNet& other, const PolicyInput& state,
                                           const torch::Tensor& action) override;

 private:
  // The value [B, 1] from trunk features [B, trunk out_features()].
  torch::Tensor Head(const torch::Tensor& features, const PolicyInput& state,
                     const torch::Tensor& action);

  std::shared_ptr<LaserTrunk> trunk_;
  torch::nn::Linear velocity_{nullptr}, goal_{nullptr}, action_{nullptr};
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr}, out_{nullptr};
  double slope_;
};

// Number of scalar parameters of a module (all of its parameters, trainable or not).
int64_t ParameterCount(const torch::nn::Module& module);

}  // namespace socnav::common::nn
