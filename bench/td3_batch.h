#pragma once
// Random TD3 inputs shaped as cfg's networks expect, with obstacle maps as sparse as real ones:
// what the learning benchmarks and the TD3 profile feed the networks.

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "common/nn/policy_net.h"
#include "idl/config.pb.h"
#include "learner/td3.h"

namespace socnav::bench {

constexpr double kMapDensity = 0.03;  // share of set voxels in real obstacle-map stacks

// B random states: binary laser inputs (kMapDensity set), velocity and goal uniform in [0, 1].
inline common::nn::PolicyInput RandomState(const config::Config& cfg, int64_t b) {
  std::vector<int64_t> shape = common::nn::LaserShape(cfg);
  shape.insert(shape.begin(), b);
  return {(torch::rand(shape) < kMapDensity).to(torch::kFloat), torch::rand({b, 2}),
          torch::rand({b, 2})};
}

// A TD3 batch of B random transitions on `device`, none terminal.
inline learner::Td3Batch RandomTd3Batch(const config::Config& cfg, int64_t b,
                                        const torch::Device& device) {
  return {RandomState(cfg, b).To(device), (torch::rand({b, 2}) * 2 - 1).to(device),
          torch::rand({b, 1}).to(device), torch::zeros({b, 1}).to(device),
          RandomState(cfg, b).To(device)};
}

}  // namespace socnav::bench
