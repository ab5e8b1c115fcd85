#include "actors/torch_policy.h"

#include <stdexcept>
#include <utility>

namespace socnav::actors {

TorchPolicy::TorchPolicy(std::shared_ptr<common::nn::PolicyActor> net, uint64_t version,
                         torch::Device device)
    : net_(std::move(net)), version_(version), device_(device) {
  if (!net_) throw std::invalid_argument("TorchPolicy: null network");
}

std::vector<Action> TorchPolicy::Act(const PolicyBatch& batch) {
  std::vector<Action> out(batch.size);
  if (batch.size == 0) return out;
  const auto n = static_cast<int64_t>(batch.size);
  std::vector<int64_t> laser_shape{n};
  laser_shape.insert(laser_shape.end(), batch.laser_shape.begin(), batch.laser_shape.end());
  // from_blob only reads: the batch outlives the forward pass.
  auto* laser = const_cast<float*>(batch.laser.data());
  auto* velocity = const_cast<float*>(batch.velocity.data());
  auto* goal = const_cast<float*>(batch.goal.data());
  common::nn::PolicyInput input{torch::from_blob(laser, laser_shape, torch::kFloat),
                                torch::from_blob(velocity, {n, 2}, torch::kFloat),
                                torch::from_blob(goal, {n, 2}, torch::kFloat)};
  torch::NoGradGuard no_grad;
  const torch::Tensor actions =
      net_->forward(input.To(device_)).to(torch::kCPU, torch::kFloat).contiguous();
  const float* a = actions.data_ptr<float>();
  for (int64_t i = 0; i < n; ++i) out[i] = {a[2 * i], a[2 * i + 1]};
  return out;
}

}  // namespace socnav::actors
