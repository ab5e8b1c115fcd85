#include "learner/flat_parameters.h"

#include <c10/util/string_utils.h>

#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace socnav::learner {
namespace {

// The view of `buffer` that parameter `i` occupies, shaped like `like`.
torch::Tensor ViewOf(const torch::Tensor& buffer, int64_t offset, const torch::Tensor& like) {
  return buffer.narrow(0, offset, like.numel()).view(like.sizes());
}

bool Views(const torch::Tensor& t, const torch::Tensor& buffer, int64_t offset) {
  return t.defined() && t.is_contiguous() &&
         t.data_ptr<float>() == buffer.data_ptr<float>() + offset;
}

std::string StateKey(const torch::Tensor& p) {
  return c10::guts::to_string(p.unsafeGetTensorImpl());
}

}  // namespace

FlatParameters::FlatParameters(std::vector<torch::Tensor> params) : params_(std::move(params)) {
  if (params_.empty()) throw std::invalid_argument("FlatParameters: no parameters");
  torch::NoGradGuard no_grad;
  offsets_.push_back(0);
  for (const auto& p : params_) {
    if (!p.defined() || p.scalar_type() != torch::kFloat || p.device() != params_[0].device()) {
      throw std::invalid_argument(
          "FlatParameters: every parameter must be a defined float32 tensor on one device");
    }
    offsets_.push_back(offsets_.back() + p.numel());
  }
  const auto options = params_[0].options();
  values_ = torch::empty({offsets_.back()}, options);
  grads_ = torch::zeros({offsets_.back()}, options);
  for (std::size_t i = 0; i < params_.size(); ++i) {
    torch::Tensor view = ViewOf(values_, offsets_[i], params_[i]);
    view.copy_(params_[i]);
    params_[i].set_data(view);
    grad_views_.push_back(ViewOf(grads_, offsets_[i], params_[i]));
  }
}

const torch::Tensor& FlatParameters::values() {
  Rebind();
  return values_;
}

void FlatParameters::Rebind() {
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    if (Views(params_[i], values_, offsets_[i])) continue;
    if (params_[i].sizes() != grad_views_[i].sizes()) {
      throw std::invalid_argument("FlatParameters: parameter " + std::to_string(i) +
                                  " changed its shape");
    }
    torch::Tensor view = ViewOf(values_, offsets_[i], params_[i]);
    view.copy_(params_[i]);
    params_[i].set_data(view);
  }
}

const torch::Tensor& FlatParameters::SetGradients(const std::vector<torch::Tensor>& grads) {
  if (grads.size() != params_.size()) {
    throw std::invalid_argument("FlatParameters: " + std::to_string(grads.size()) +
                                " gradients for " + std::to_string(params_.size()) + " parameters");
  }
  std::vector<torch::Tensor> flat;
  flat.reserve(grads.size());
  for (const auto& g : grads) flat.push_back(g.reshape({-1}));
  torch::cat_out(grads_, flat);
  for (std::size_t i = 0; i < params_.size(); ++i) params_[i].mutable_grad() = grad_views_[i];
  return grads_;
}

void SoftUpdateFlat(FlatParameters& target, FlatParameters& source, double tau) {
  torch::NoGradGuard no_grad;
  const torch::Tensor& t = target.values();
  const torch::Tensor& s = source.values();
  if (t.sizes() != s.sizes() || target.tensors().size() != source.tensors().size()) {
    throw std::invalid_argument("SoftUpdateFlat: target and source are laid out differently");
  }
  t.lerp_(s, tau);
}

FlatAdam::FlatAdam(torch::optim::Adam* optimizer, FlatParameters* params)
    : optimizer_(optimizer), params_(params) {
  if (optimizer_->param_groups().size() != 1 ||
      optimizer_->param_groups()[0].params().size() != params_->tensors().size()) {
    throw std::invalid_argument("FlatAdam: the optimizer must have one group of the parameters");
  }
  const auto& group = optimizer_->param_groups()[0].params();
  for (std::size_t i = 0; i < group.size(); ++i) {
    if (!group[i].is_same(params_->tensors()[i])) {
      throw std::invalid_argument("FlatAdam: optimizer parameter " + std::to_string(i) +
                                  " is not the flat set's");
    }
  }
  const auto& options =
      static_cast<const torch::optim::AdamOptions&>(optimizer_->param_groups()[0].options());
  if (options.amsgrad()) throw std::invalid_argument("FlatAdam: AMSGrad is not supported");
  exp_avg_ = torch::zeros_like(params_->values());
  exp_avg_sq_ = torch::zeros_like(params_->values());
}

bool FlatAdam::BindState() {
  torch::NoGradGuard no_grad;
  const std::vector<torch::Tensor>& params = params_->tensors();
  auto& states = optimizer_->state();
  int64_t offset = 0;
  std::optional<int64_t> step;
  bool same_step = true;
  states_.clear();
  for (const auto& p : params) {
    auto& slot = states[StateKey(p)];
    if (!slot) {
      auto fresh = std::make_unique<torch::optim::AdamParamState>();
      fresh->exp_avg(ViewOf(exp_avg_, offset, p).zero_());
      fresh->exp_avg_sq(ViewOf(exp_avg_sq_, offset, p).zero_());
      slot = std::move(fresh);
    }
    auto& state = static_cast<torch::optim::AdamParamState&>(*slot);
    if (!Views(state.exp_avg(), exp_avg_, offset)) {
      state.exp_avg(ViewOf(exp_avg_, offset, p).copy_(state.exp_avg()));
    }
    if (!Views(state.exp_avg_sq(), exp_avg_sq_, offset)) {
      state.exp_avg_sq(ViewOf(exp_avg_sq_, offset, p).copy_(state.exp_avg_sq()));
    }
    states_.push_back(&state);
    if (step && *step != state.step()) same_step = false;
    step = state.step();
    offset += p.numel();
  }
  return same_step;
}

void FlatAdam::Step() {
  torch::NoGradGuard no_grad;
  const torch::Tensor& values = params_->values();
  if (!BindState()) {
    optimizer_->step();
    return;
  }
  const auto& options =
      static_cast<const torch::optim::AdamOptions&>(optimizer_->param_groups()[0].options());
  for (torch::optim::AdamParamState* state : states_) state->step(state->step() + 1);
  const int64_t step = states_.front()->step();
  // torch::optim::Adam::step (LibTorch 1.13), on the whole buffers at once.
  const double beta1 = std::get<0>(options.betas()), beta2 = std::get<1>(options.betas());
  const double bias_correction1 = 1 - std::pow(beta1, step);
  const double bias_correction2 = 1 - std::pow(beta2, step);
  torch::Tensor grad = params_->gradients();
  if (options.weight_decay() != 0) grad = grad.add(values, options.weight_decay());
  exp_avg_.mul_(beta1).add_(grad, 1 - beta1);
  exp_avg_sq_.mul_(beta2).addcmul_(grad, grad, 1 - beta2);
  const torch::Tensor denom =
      (exp_avg_sq_.sqrt() / std::sqrt(bias_correction2)).add_(options.eps());
  values.addcdiv_(exp_avg_, denom, -options.lr() / bias_correction1);
}

}  // namespace socnav::learner
