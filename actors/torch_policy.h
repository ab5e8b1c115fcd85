#pragma once
// The real shared policy: a common::nn::PolicyActor with its weights' version, run without autograd
// on one batch of agents per call. New weights arrive as a new TorchPolicy (ActorLoop swaps the
// pointer), so an instance is never written to while it runs.

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "actors/actor_loop.h"
#include "common/nn/policy_net.h"

namespace socnav::actors {

class TorchPolicy : public Policy {
 public:
  // Runs `net` (weights of `version`) on `device`; throws std::invalid_argument on a null net.
  TorchPolicy(std::shared_ptr<common::nn::PolicyActor> net, uint64_t version, torch::Device device);

  std::vector<Action> Act(const PolicyBatch& batch) override;
  uint64_t version() const override { return version_; }

 private:
  std::shared_ptr<common::nn::PolicyActor> net_;
  uint64_t version_;
  torch::Device device_;
};

}  // namespace socnav::actors
