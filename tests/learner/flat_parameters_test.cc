// FlatParameters / FlatAdam: the flat Adam step is torch::optim::Adam's to the bit, also after a
// checkpoint restore replaced parameter data and Adam state; soft updates over flat buffers.
#include "learner/flat_parameters.h"

#include <c10/util/string_utils.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <memory>
#include <vector>

namespace socnav::learner {
namespace {

std::vector<torch::Tensor> MakeParams() {
  torch::manual_seed(5);
  return {torch::randn({3, 4}, torch::requires_grad()), torch::randn({7}, torch::requires_grad()),
          torch::randn({2, 1, 3}, torch::requires_grad())};
}

std::vector<torch::Tensor> Clones(const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> out;
  for (const auto& p : params) out.push_back(p.detach().clone().requires_grad_(true));
  return out;
}

std::vector<torch::Tensor> RandomGrads(const std::vector<torch::Tensor>& like) {
  std::vector<torch::Tensor> out;
  for (const auto& p : like) out.push_back(torch::randn_like(p) * 0.1);
  return out;
}

void ExpectEqual(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_TRUE(torch::equal(a[i], b[i])) << "tensor " << i;
}

// One step of the reference Adam with `grads`.
void ReferenceStep(torch::optim::Adam& adam, const std::vector<torch::Tensor>& params,
                   const std::vector<torch::Tensor>& grads) {
  for (std::size_t i = 0; i < params.size(); ++i) params[i].mutable_grad() = grads[i].clone();
  adam.step();
}

// The same parameters under torch::optim::Adam and under FlatParameters + FlatAdam.
struct AdamPair {
  explicit AdamPair(double lr)
      : reference(MakeParams()),
        params(Clones(reference)),
        reference_adam(reference, torch::optim::AdamOptions(lr)),
        flat(params),
        adam(flat.tensors(), torch::optim::AdamOptions(lr)),
        flat_adam(&adam, &flat) {}

  // One step of both with the same random gradients.
  void Step() {
    const std::vector<torch::Tensor> grads = RandomGrads(reference);
    ReferenceStep(reference_adam, reference, grads);
    flat.SetGradients(grads);
    flat_adam.Step();
  }

  std::vector<torch::Tensor> reference, params;
  torch::optim::Adam reference_adam;
  FlatParameters flat;
  torch::optim::Adam adam;
  FlatAdam flat_adam;
};

TEST(FlatParametersTest, ParametersBecomeViewsOfOneBufferWithTheirValues) {
  std::vector<torch::Tensor> params = MakeParams();
  const std::vector<torch::Tensor> before = Clones(params);
  FlatParameters flat(params);
  ExpectEqual(params, before);
  EXPECT_EQ(flat.values().numel(), 12 + 7 + 6);
  {
    torch::NoGradGuard no_grad;
    flat.values().fill_(2.0f);
  }
  for (const auto& p : params) EXPECT_TRUE(torch::all(p == 2.0f).item<bool>());
  EXPECT_THROW(FlatParameters({torch::zeros({2}, torch::kDouble)}), std::invalid_argument);
  EXPECT_THROW(FlatParameters(std::vector<torch::Tensor>{}), std::invalid_argument);
}

TEST(FlatParametersTest, FlatAdamStepsExactlyLikeTorchAdam) {
  AdamPair pair(3e-4);
  torch::manual_seed(6);
  for (int step = 0; step < 5; ++step) pair.Step();
  const auto& [reference, params, reference_adam, flat, adam, flat_adam] = pair;
  ExpectEqual(params, reference);
  for (std::size_t i = 0; i < params.size(); ++i) {
    const auto& mine = static_cast<torch::optim::AdamParamState&>(
        *adam.state().at(c10::guts::to_string(params[i].unsafeGetTensorImpl())));
    const auto& theirs = static_cast<torch::optim::AdamParamState&>(
        *reference_adam.state().at(c10::guts::to_string(reference[i].unsafeGetTensorImpl())));
    EXPECT_EQ(mine.step(), 5);
    EXPECT_TRUE(torch::equal(mine.exp_avg(), theirs.exp_avg()));
    EXPECT_TRUE(torch::equal(mine.exp_avg_sq(), theirs.exp_avg_sq()));
  }
}

// What a checkpoint restore does: new data for the parameters and new Adam state objects.
TEST(FlatParametersTest, ContinuesExactlyAfterDataAndStateWereReplaced) {
  AdamPair pair(1e-2);
  torch::manual_seed(7);
  for (int step = 0; step < 3; ++step) pair.Step();
  std::vector<torch::Tensor>& params = pair.params;
  torch::optim::Adam& adam = pair.adam;
  {
    torch::NoGradGuard no_grad;
    for (auto& p : params) p.set_data(p.detach().clone());
  }
  for (const auto& p : params) {
    auto& slot = adam.state().at(c10::guts::to_string(p.unsafeGetTensorImpl()));
    const auto& old = static_cast<torch::optim::AdamParamState&>(*slot);
    auto restored = std::make_unique<torch::optim::AdamParamState>();
    restored->step(old.step());
    restored->exp_avg(old.exp_avg().clone());
    restored->exp_avg_sq(old.exp_avg_sq().clone());
    slot = std::move(restored);
  }
  for (int step = 0; step < 2; ++step) pair.Step();
  ExpectEqual(params, pair.reference);
  {
    torch::NoGradGuard no_grad;
    pair.flat.values().zero_();
  }
  for (const auto& p : params) EXPECT_TRUE(torch::all(p == 0.0f).item<bool>()) << "views again";
}

TEST(FlatParametersTest, SetGradientsGivesEveryParameterItsGradient) {
  std::vector<torch::Tensor> params = MakeParams();
  FlatParameters flat(params);
  const std::vector<torch::Tensor> grads = RandomGrads(params);
  const torch::Tensor& buffer = flat.SetGradients(grads);
  ExpectEqual({params[0].grad(), params[1].grad(), params[2].grad()}, grads);
  EXPECT_TRUE(torch::equal(buffer.narrow(0, 12, 7), grads[1]));
  EXPECT_THROW(flat.SetGradients({grads[0]}), std::invalid_argument);
}

TEST(FlatParametersTest, SoftUpdateFlatMovesTargetsByTau) {
  std::vector<torch::Tensor> target = {torch::tensor({1.0f, 2.0f}), torch::tensor({4.0f})};
  std::vector<torch::Tensor> source = {torch::tensor({5.0f, -2.0f}), torch::tensor({0.0f})};
  FlatParameters flat_target(target), flat_source(source);
  SoftUpdateFlat(flat_target, flat_source, 0.25);
  EXPECT_TRUE(torch::allclose(target[0], torch::tensor({2.0f, 1.0f})));
  EXPECT_NEAR(target[1].item<float>(), 3.0f, 1e-6);
  FlatParameters other({torch::zeros({4})});
  EXPECT_THROW(SoftUpdateFlat(other, flat_source, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::learner
