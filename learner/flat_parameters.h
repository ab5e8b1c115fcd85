#pragma once
// Parameter tensors kept as views into one contiguous buffer, with their gradients and Adam
// moments likewise, so that gradient clipping, the Adam step and soft target updates run as a few
// operators over the whole set instead of several per tensor: at the main job's network sizes an
// update's ~50 parameter tensors made those steps ~440 of its ~880 top-level operators
// (socnav-td3-profile). The Adam arithmetic is torch::optim::Adam's, operator for operator, so
// parameters come out bit-identical; the Adam object keeps owning the state that checkpoints save
// and restore.

#include <torch/torch.h>

#include <cstdint>
#include <vector>

namespace socnav::learner {

class FlatParameters {
 public:
  // Copies the values of `params` (defined, float32, all on one device) into one buffer and makes
  // each parameter a view of it; throws std::invalid_argument otherwise.
  explicit FlatParameters(std::vector<torch::Tensor> params);

  // The parameters, in the order given.
  const std::vector<torch::Tensor>& tensors() const { return params_; }

  // The buffer every parameter views, [total elements]; Rebind()s first.
  const torch::Tensor& values();

  // Views the buffer again from every parameter whose data was replaced rather than copied into
  // (e.g. a checkpoint load that set new data), keeping the new values. Cheap when none was.
  void Rebind();

  // Writes `grads` (one per parameter, same shapes) into the gradient buffer with one operator,
  // sets each parameter's grad() to its view of it, and returns the buffer, [total elements].
  const torch::Tensor& SetGradients(const std::vector<torch::Tensor>& grads);

  // The gradient buffer SetGradients last wrote, [total elements].
  const torch::Tensor& gradients() const { return grads_; }

 private:
  std::vector<torch::Tensor> params_;
  std::vector<int64_t> offsets_;  // of each parameter in the buffers, then the total
  torch::Tensor values_, grads_;
  std::vector<torch::Tensor> grad_views_;
};

// target <- tau * source + (1 - tau) * target over whole buffers (TD3's soft target update);
// throws std::invalid_argument when the two are not laid out alike.
void SoftUpdateFlat(FlatParameters& target, FlatParameters& source, double tau);

// torch::optim::Adam's step over one FlatParameters, in a handful of operators.
class FlatAdam {
 public:
  // Steps `optimizer` (one parameter group over exactly params' tensors, no AMSGrad; both must
  // outlive this) over the buffers of `params`; throws std::invalid_argument otherwise.
  FlatAdam(torch::optim::Adam* optimizer, FlatParameters* params);

  // One Adam step with the gradients last given to params.SetGradients. Parameters whose Adam
  // state was replaced (a checkpoint restore) are folded back into the moment buffers first; if
  // their step counts then differ, torch::optim::Adam::step runs instead.
  void Step();

 private:
  // Whether every parameter's Adam state views the moment buffers with one common step count;
  // creates missing states, re-views replaced ones and keeps them in states_.
  bool BindState();

  torch::optim::Adam* optimizer_;
  FlatParameters* params_;
  torch::Tensor exp_avg_, exp_avg_sq_;
  std::vector<torch::optim::AdamParamState*> states_;  // by parameter, as BindState left them
};

}  // namespace socnav::learner
