#pragma once
// A received actor network as the PolicyFn that imagined rollouts act with.

#include <torch/torch.h>

#include <memory>

#include "common/nn/policy_net.h"
#include "modelserver/rollout.h"

namespace socnav::modelserver {

// Deterministic actions (no exploration noise) of `actor` on `device` for uint8 0/1 stacks and
// normalized velocity and goal on the CPU; the actions come back as CPU float [B, 2]. Throws
// std::invalid_argument on a null actor.
PolicyFn ActorPolicyFn(std::shared_ptr<common::nn::PolicyActor> actor, torch::Device device);

}  // namespace socnav::modelserver
