#include "learner/td3.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace socnav::learner {
namespace {

std::string Sizes(torch::IntArrayRef sizes) {
  std::ostringstream s;
  s << sizes;
  return s.str();
}

void CheckSameArchitecture(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b,
                           const char* what) {
  if (a.size() != b.size()) throw std::invalid_argument(std::string(what) + ": module mismatch");
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].sizes() != b[i].sizes()) {
      throw std::invalid_argument(std::string(what) + ": parameter " + std::to_string(i) + " is " +
                                  Sizes(a[i].sizes()) + " in the target and " +
                                  Sizes(b[i].sizes()) + " in the source");
    }
  }
}

// QFit of rows [begin, end) of q [B, 1] against target [B, 1].
QFit Fit(const torch::Tensor& q, const torch::Tensor& target, int64_t begin, int64_t end) {
  const torch::Tensor rows = q.detach().slice(0, begin, end);
  return {rows.mean().item<double>(),
          (rows - target.slice(0, begin, end)).abs().mean().item<double>()};
}

// Freezes a target network: no gradients are ever taken through its parameters.
template <typename Net>
std::shared_ptr<Net> MakeTarget(const std::shared_ptr<Net>& online, std::shared_ptr<Net> target,
                                const torch::Device& device) {
  target->to(device);
  HardUpdate(*target, *online);
  for (auto& p : target->parameters()) p.set_requires_grad(false);
  target->eval();
  return target;
}

}  // namespace

Td3::Td3(const config::Td3Config& cfg, const ActorFactory& make_actor,
         const CriticFactory& make_critic, torch::Device device)
    : cfg_(cfg), device_(device) {
  actor_ = make_actor();
  actor_->to(device_);
  target_actor_ = MakeTarget(actor_, make_actor(), device_);
  std::vector<torch::Tensor> critic_params, target_critic_params;
  for (int i = 0; i < 2; ++i) {
    critics_[i] = make_critic();
    critics_[i]->to(device_);
    target_critics_[i] = MakeTarget(critics_[i], make_critic(), device_);
    for (auto& p : critics_[i]->parameters()) critic_params.push_back(p);
    for (auto& p : target_critics_[i]->parameters()) target_critic_params.push_back(p);
  }
  actor_params_ = std::make_unique<FlatParameters>(actor_->parameters());
  critic_params_ = std::make_unique<FlatParameters>(critic_params);
  target_actor_params_ = std::make_unique<FlatParameters>(target_actor_->parameters());
  target_critic_params_ = std::make_unique<FlatParameters>(target_critic_params);
  actor_opt_ = std::make_unique<torch::optim::Adam>(actor_params_->tensors(),
                                                    torch::optim::AdamOptions(cfg_.actor_lr()));
  critic_opt_ = std::make_unique<torch::optim::Adam>(critic_params_->tensors(),
                                                     torch::optim::AdamOptions(cfg_.critic_lr()));
  actor_adam_ = std::make_unique<FlatAdam>(actor_opt_.get(), actor_params_.get());
  critic_adam_ = std::make_unique<FlatAdam>(critic_opt_.get(), critic_params_.get());
}

torch::Tensor Td3::Target(const Td3Batch& batch) {
  torch::NoGradGuard no_grad;
  const int64_t b = batch.reward.size(0);
  CheckShape(batch.reward, {b, 1}, "Td3 reward");
  CheckShape(batch.done, {b, 1}, "Td3 done");
  const common::nn::PolicyInput next = batch.next_state.To(device_);
  torch::Tensor next_action = target_actor_->forward(next);
  CheckShape(next_action, batch.action.sizes(), "Td3 target actor output");
  if (cfg_.target_noise() > 0.0) {
    const double clip = cfg_.target_noise_clip();
    next_action =
        next_action + (torch::randn_like(next_action) * cfg_.target_noise()).clamp(-clip, clip);
  }
  next_action = next_action.clamp(-1.0, 1.0);
  const auto [q1, q2] = target_critics_[0]->ForwardTwin(*target_critics_[1], next, next_action);
  CheckShape(q1, {b, 1}, "Td3 target critic 1 output");
  CheckShape(q2, {b, 1}, "Td3 target critic 2 output");
  const torch::Tensor reward = batch.reward.to(device_, torch::kFloat);
  const torch::Tensor done = batch.done.to(device_, torch::kFloat);
  torch::Tensor target = reward + cfg_.gamma() * (1.0 - done) * torch::min(q1, q2);
  CheckShape(target, {b, 1}, "Td3 target");
  return target;
}

double SaturatedFraction(const torch::Tensor& u) {
  return (u.detach().abs() > kSaturatedPreactivation).to(torch::kDouble).mean().item<double>();
}

bool Td3::Step(const torch::Tensor& loss, FlatParameters& params, FlatAdam& adam) {
  if (!std::isfinite(loss.item<double>())) return false;
  const torch::Tensor& grads = params.SetGradients(torch::autograd::grad({loss}, params.tensors()));
  const double norm = grads.norm().item<double>();
  if (!std::isfinite(norm)) return false;
  const double max_norm = cfg_.grad_clip_norm();
  if (max_norm > 0.0 && norm > max_norm) grads.mul_(max_norm / (norm + 1e-6));
  adam.Step();
  return true;
}

Td3UpdateStats Td3::Update(const Td3Batch& batch) {
  Td3UpdateStats stats;
  const int64_t b = batch.reward.size(0);
  CheckShape(batch.action, {b, batch.action.size(-1)}, "Td3 action");
  const torch::Tensor target = Target(batch);
  const common::nn::PolicyInput state = batch.state.To(device_);
  const torch::Tensor action = batch.action.to(device_, torch::kFloat);

  const auto [q1, q2] = critics_[0]->ForwardTwin(*critics_[1], state, action);
  CheckShape(q1, {b, 1}, "Td3 critic 1 output");
  CheckShape(q2, {b, 1}, "Td3 critic 2 output");
  const torch::Tensor critic_loss = torch::mse_loss(q1, target) + torch::mse_loss(q2, target);
  stats.critic_loss = critic_loss.item<double>();
  stats.mean_q = q1.mean().item<double>();
  const int64_t imagined_rows = batch.imagined_rows;
  if (imagined_rows < 0 || imagined_rows > b) {
    throw std::invalid_argument("Td3: imagined_rows " + std::to_string(imagined_rows) +
                                " outside [0, " + std::to_string(b) + "]");
  }
  if (imagined_rows < b) stats.real = Fit(q1, target, 0, b - imagined_rows);
  if (imagined_rows > 0) stats.imagined = Fit(q1, target, b - imagined_rows, b);

  bool applied = Step(critic_loss, *critic_params_, *critic_adam_);
  if (applied) {
    ++updates_;
    if (updates_ % cfg_.policy_delay() == 0) {
      const torch::Tensor u = actor_->Preactivation(state);
      const torch::Tensor q_loss = -critics_[0]->forward(state, torch::tanh(u)).mean();
      stats.actor_loss = q_loss.item<double>();
      stats.actor_saturation = SaturatedFraction(u);
      const double penalty = cfg_.actor_preactivation_penalty();
      const torch::Tensor actor_loss =
          penalty > 0.0 ? q_loss + penalty * u.square().mean() : q_loss;
      applied = Step(actor_loss, *actor_params_, *actor_adam_);
      if (applied) {
        SoftUpdateFlat(*target_actor_params_, *actor_params_, cfg_.tau());
        SoftUpdateFlat(*target_critic_params_, *critic_params_, cfg_.tau());
      }
    }
  }
  if (!applied) ++skipped_;
  stats.skipped = !applied;
  stats.skipped_total = skipped_;
  stats.updates_total = updates_;
  return stats;
}

void HardUpdate(torch::nn::Module& target, const torch::nn::Module& source) {
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor> tp = target.parameters(), sp = source.parameters();
  CheckSameArchitecture(tp, sp, "HardUpdate");
  for (std::size_t i = 0; i < tp.size(); ++i) tp[i].copy_(sp[i]);
  const std::vector<torch::Tensor> tb = target.buffers(), sb = source.buffers();
  CheckSameArchitecture(tb, sb, "HardUpdate");
  for (std::size_t i = 0; i < tb.size(); ++i) tb[i].copy_(sb[i]);
}

void CheckShape(const torch::Tensor& t, torch::IntArrayRef expected, const char* what) {
  if (!t.defined() || t.sizes() != expected) {
    throw std::invalid_argument(std::string(what) + " must be " + Sizes(expected) + ", got " +
                                (t.defined() ? Sizes(t.sizes()) : std::string("undefined")));
  }
}

}  // namespace socnav::learner
