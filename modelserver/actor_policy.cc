#include "modelserver/actor_policy.h"

#include <stdexcept>
#include <utility>

namespace socnav::modelserver {

PolicyFn ActorPolicyFn(std::shared_ptr<common::nn::PolicyActor> actor, torch::Device device) {
  if (!actor) throw std::invalid_argument("ActorPolicyFn: null actor network");
  return [actor = std::move(actor), device](
             const torch::Tensor& stack, const torch::Tensor& velocity, const torch::Tensor& goal) {
    torch::NoGradGuard no_grad;
    const common::nn::PolicyInput input{stack.to(torch::kFloat), velocity.to(torch::kFloat),
                                        goal.to(torch::kFloat)};
    return actor->forward(input.To(device)).to(torch::kCPU, torch::kFloat);
  };
}

}  // namespace socnav::modelserver
