#pragma once
// Held-out early stop, shared by the ensemble's members (ensemble.h, MBPO's: a better loss is
// 1 % lower) and the prediction study (prediction_study.h, to convergence: any lower loss is a
// new best): the ensemble's threshold, and the weight snapshots that bring back the best
// epoch's weights.

#include <torch/torch.h>

#include <vector>

namespace socnav::modelserver {

// An ensemble member's epoch improves on its best held-out loss when it is this much (1 %) lower.
inline constexpr double kMinRelativeImprovement = 0.01;

// Copies of every parameter and buffer of `module`, in its own order.
std::vector<torch::Tensor> CloneState(const torch::nn::Module& module);

// Writes a CloneState of the same module back into it.
void LoadState(torch::nn::Module& module, const std::vector<torch::Tensor>& state);

}  // namespace socnav::modelserver
