#pragma once
// MBPO's held-out early stop, shared by the ensemble's members (ensemble.h) and the prediction
// study (prediction_study.h): what counts as a better held-out loss, and the weight snapshots
// that bring back the best epoch's weights.

#include <torch/torch.h>

#include <vector>

namespace socnav::modelserver {

// An epoch improves on the best held-out loss when it is this much (1 %) lower.
inline constexpr double kMinRelativeImprovement = 0.01;

// Copies of every parameter and buffer of `module`, in its own order.
std::vector<torch::Tensor> CloneState(const torch::nn::Module& module);

// Writes a CloneState of the same module back into it.
void LoadState(torch::nn::Module& module, const std::vector<torch::Tensor>& state);

}  // namespace socnav::modelserver
