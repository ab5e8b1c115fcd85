#include "modelserver/early_stop.h"

namespace socnav::modelserver {

std::vector<torch::Tensor> CloneState(const torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> out;
  for (const torch::Tensor& p : module.parameters()) out.push_back(p.detach().clone());
  for (const torch::Tensor& b : module.buffers()) out.push_back(b.detach().clone());
  return out;
}

void LoadState(torch::nn::Module& module, const std::vector<torch::Tensor>& state) {
  torch::NoGradGuard no_grad;
  std::size_t i = 0;
  for (torch::Tensor& p : module.parameters()) p.copy_(state[i++]);
  for (torch::Tensor& b : module.buffers()) b.copy_(state[i++]);
}

}  // namespace socnav::modelserver
