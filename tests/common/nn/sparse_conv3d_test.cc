// SparseBinaryConv3dLeakyPool and SparseConvLeakyPool3d against the dense LibTorch composition
// conv3d -> leaky_relu -> max_pool3d, values and weight/bias gradients.
#include "common/nn/sparse_conv3d.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace socnav::common::nn {
namespace {

torch::Tensor Dense(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                    double slope, std::array<int64_t, 3> pool) {
  return torch::max_pool3d(
      torch::leaky_relu(torch::conv3d(x, weight, bias, {1, 1, 1}, {1, 1, 1}), slope), pool, pool);
}

// Expects max |actual - expected| <= tolerance * max(1, max |expected|).
void ExpectClose(const torch::Tensor& actual, const torch::Tensor& expected, double tolerance,
                 const std::string& what) {
  ASSERT_EQ(actual.sizes(), expected.sizes()) << what;
  const double scale = std::max(1.0, expected.abs().max().item<double>());
  const double error = (actual - expected).abs().max().item<double>();
  EXPECT_LE(error, tolerance * scale) << what << ": max error " << error << " at scale " << scale;
}

struct Case {
  int64_t batch;
  int64_t channels;
  double density;  // fraction of voxels set; 0 and 1 give all-zero and all-one inputs
  std::vector<int64_t> dhw;
  std::array<int64_t, 3> pool;
  double slope;
};

std::string Describe(const Case& c) {
  std::string name = "B" + std::to_string(c.batch) + "_C" + std::to_string(c.channels) + "_P" +
                     std::to_string(static_cast<int>(std::lround(c.density * 100))) + "_D";
  for (int64_t s : c.dhw) name += std::to_string(s) + "x";
  name += "pool";
  for (int64_t p : c.pool) name += std::to_string(p);
  name += "_S" + std::to_string(static_cast<int>(std::lround(c.slope * 100)));
  return name;
}

void PrintTo(const Case& c, std::ostream* os) { *os << Describe(c); }

std::string CaseName(const testing::TestParamInfo<Case>& info) { return Describe(info.param); }

class SparseConvMatchesDense : public testing::TestWithParam<Case> {};

TEST_P(SparseConvMatchesDense, ForwardAndGradients) {
  const Case& c = GetParam();
  torch::manual_seed(c.batch * 1000 + c.channels * 10 + static_cast<int64_t>(c.density * 100));
  std::vector<int64_t> sizes = {c.batch, 1};
  sizes.insert(sizes.end(), c.dhw.begin(), c.dhw.end());
  const torch::Tensor x = (torch::rand(sizes) < c.density).to(torch::kFloat);
  const torch::Tensor weight = (torch::randn({c.channels, 1, 3, 3, 3}) * 0.5).requires_grad_();
  const torch::Tensor bias = (torch::randn({c.channels}) * 0.5 - 0.5).requires_grad_();

  const torch::Tensor expected = Dense(x, weight, bias, c.slope, c.pool);
  const torch::Tensor actual = SparseBinaryConv3dLeakyPool(x, weight, bias, c.slope, c.pool);
  ExpectClose(actual, expected, 1e-5, "forward");
  if (c.slope < 1.0) {
    EXPECT_FALSE(torch::allclose(expected, Dense(x, weight, bias, 1.0, c.pool)))
        << "the case should exercise LeakyReLU";
  }

  const torch::Tensor upstream = torch::randn(expected.sizes());
  const auto dense_grads = torch::autograd::grad({expected}, {weight, bias}, {upstream});
  const auto sparse_grads = torch::autograd::grad({actual}, {weight, bias}, {upstream});
  ExpectClose(sparse_grads[0], dense_grads[0], 1e-5, "weight gradient");
  ExpectClose(sparse_grads[1], dense_grads[1], 1e-5, "bias gradient");
}

INSTANTIATE_TEST_SUITE_P(Cases, SparseConvMatchesDense,
                         testing::Values(Case{1, 4, 0.03, {6, 12, 16}, {2, 2, 2}, 0.01},
                                         Case{5, 4, 0.01, {6, 12, 16}, {2, 2, 2}, 0.01},
                                         Case{5, 4, 0.03, {6, 12, 16}, {2, 2, 2}, 0.2},
                                         Case{5, 4, 0.3, {6, 12, 16}, {2, 2, 2}, 0.01},
                                         Case{5, 1, 0.03, {6, 12, 16}, {2, 2, 2}, 0.1},
                                         Case{5, 6, 0.03, {6, 12, 16}, {2, 2, 2}, 0.1},
                                         Case{1, 8, 0.3, {4, 8, 8}, {1, 2, 2}, 0.1},
                                         Case{5, 4, 0.0, {6, 12, 16}, {2, 2, 2}, 0.1},
                                         Case{5, 4, 1.0, {6, 12, 16}, {2, 2, 2}, 0.1},
                                         Case{1, 3, 1.0, {4, 6, 6}, {1, 2, 2}, 0.1},
                                         Case{5, 5, 0.3, {7, 11, 13}, {2, 3, 2}, 0.05},
                                         Case{1, 4, 0.1, {5, 9, 9}, {1, 1, 1}, 0.1},
                                         Case{5, 4, 0.3, {6, 12, 16}, {2, 2, 2}, 1.0},
                                         Case{5, 4, 0.3, {6, 12, 16}, {2, 2, 2}, 0.0},
                                         Case{2, 4, 0.03, {10, 80, 160}, {2, 2, 2}, 0.01}),
                         CaseName);

TEST(SparseConv, NonBinarySparseInputIsExact) {
  torch::manual_seed(7);
  const torch::Tensor x =
      (torch::rand({3, 1, 6, 10, 12}) < 0.1).to(torch::kFloat) * torch::randn({3, 1, 6, 10, 12});
  const torch::Tensor weight = (torch::randn({4, 1, 3, 3, 3}) * 0.5).requires_grad_();
  const torch::Tensor bias = (torch::randn({4}) * 0.5).requires_grad_();
  const torch::Tensor expected = Dense(x, weight, bias, 0.1, {2, 2, 2});
  const torch::Tensor actual = SparseBinaryConv3dLeakyPool(x, weight, bias, 0.1, {2, 2, 2});
  ExpectClose(actual, expected, 1e-5, "forward");
  const torch::Tensor upstream = torch::randn(expected.sizes());
  const auto dense_grads = torch::autograd::grad({expected}, {weight, bias}, {upstream});
  const auto sparse_grads = torch::autograd::grad({actual}, {weight, bias}, {upstream});
  ExpectClose(sparse_grads[0], dense_grads[0], 1e-5, "weight gradient");
  ExpectClose(sparse_grads[1], dense_grads[1], 1e-5, "bias gradient");
}

TEST(SparseConv, NonContiguousInputAndNoGradMode) {
  torch::manual_seed(3);
  const torch::Tensor x =
      (torch::rand({2, 1, 6, 16, 10}) < 0.2).to(torch::kFloat).transpose(3, 4);  // [2,1,6,10,16]
  ASSERT_FALSE(x.is_contiguous());
  const torch::Tensor weight = torch::randn({4, 1, 3, 3, 3});
  const torch::Tensor bias = torch::randn({4});
  torch::NoGradGuard no_grad;
  ExpectClose(SparseBinaryConv3dLeakyPool(x, weight, bias, 0.01, {2, 2, 2}),
              Dense(x, weight, bias, 0.01, {2, 2, 2}), 1e-5, "forward");
}

TEST(SparseConv, GradientsDoNotDependOnThreadCount) {
  torch::manual_seed(11);
  const torch::Tensor x = (torch::rand({6, 1, 6, 12, 16}) < 0.1).to(torch::kFloat);
  const torch::Tensor weight = torch::randn({4, 1, 3, 3, 3}).requires_grad_();
  const torch::Tensor bias = torch::randn({4}).requires_grad_();
  const torch::Tensor upstream = torch::randn({6, 4, 3, 6, 8});
  const int threads = torch::get_num_threads();
  std::vector<torch::autograd::variable_list> grads;
  for (int n : {1, 2}) {
    torch::set_num_threads(n);
    const torch::Tensor out = SparseBinaryConv3dLeakyPool(x, weight, bias, 0.01, {2, 2, 2});
    grads.push_back(torch::autograd::grad({out}, {weight, bias}, {upstream}));
  }
  torch::set_num_threads(threads);
  EXPECT_TRUE(torch::equal(grads[0][0], grads[1][0]));
  EXPECT_TRUE(torch::equal(grads[0][1], grads[1][1]));
}

// A dense block laid out as the policy network's: a Conv3d submodule named `conv`.
struct DenseBlock : torch::nn::Module {
  explicit DenseBlock(int64_t channels)
      : conv(register_module(
            "conv", torch::nn::Conv3d(torch::nn::Conv3dOptions(1, channels, 3).padding(1)))) {}
  torch::nn::Conv3d conv;
};

TEST(SparseConvModule, HasTheParametersOfConv3d) {
  SparseConvLeakyPool3d sparse(SparseConvLeakyPool3dOptions(4).negative_slope(0.1).pool({2, 2, 2}));
  DenseBlock dense(4);
  const auto sparse_params = sparse->named_parameters();
  const auto dense_params = dense.named_parameters();
  ASSERT_EQ(sparse_params.keys(), dense_params.keys());
  EXPECT_EQ(sparse_params.keys(), (std::vector<std::string>{"conv.weight", "conv.bias"}));
  for (const auto& key : dense_params.keys()) {
    EXPECT_EQ(sparse_params[key].sizes(), dense_params[key].sizes()) << key;
  }
  // Conv3d's initialization: weight and bias uniform within 1 / sqrt(fan_in) = 1 / sqrt(27).
  const double bound = 1.0 / std::sqrt(27.0);
  EXPECT_LE(sparse->conv->weight.abs().max().item<double>(), bound);
  EXPECT_LE(sparse->conv->bias.abs().max().item<double>(), bound);
  EXPECT_GT(sparse->conv->weight.std().item<double>(), 0.3 * bound);
}

TEST(SparseConvModule, ForwardUsesTheLoadedDenseWeights) {
  torch::manual_seed(5);
  DenseBlock dense(4);
  SparseConvLeakyPool3d sparse(SparseConvLeakyPool3dOptions(4).negative_slope(0.1).pool({1, 2, 2}));
  {
    torch::NoGradGuard no_grad;
    for (const auto& item : dense.named_parameters()) {
      sparse->named_parameters()[item.key()].copy_(item.value());
    }
  }
  const torch::Tensor x = (torch::rand({2, 1, 4, 8, 12}) < 0.1).to(torch::kFloat);
  const torch::Tensor out = sparse->forward(x);
  ExpectClose(out, Dense(x, dense.conv->weight, dense.conv->bias, 0.1, {1, 2, 2}), 1e-5, "forward");
  out.sum().backward();
  EXPECT_TRUE(sparse->conv->weight.grad().defined());
  EXPECT_TRUE(sparse->conv->bias.grad().defined());

  const auto copy = std::dynamic_pointer_cast<SparseConvLeakyPool3dImpl>(sparse->clone());
  ASSERT_NE(copy, nullptr);
  EXPECT_TRUE(torch::equal(copy->conv->weight, sparse->conv->weight));
  EXPECT_NE(copy->conv->weight.data_ptr(), sparse->conv->weight.data_ptr());
}

// Expects fn to throw a c10::Error whose message contains `needle`.
void ExpectThrowsWith(const std::function<void()>& fn, const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "expected an error containing \"" << needle << "\"";
  } catch (const c10::Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(SparseConv, RejectsBadArguments) {
  const torch::Tensor x = torch::zeros({2, 1, 4, 6, 6});
  const torch::Tensor w = torch::zeros({4, 1, 3, 3, 3});
  const torch::Tensor b = torch::zeros({4});
  const std::array<int64_t, 3> pool = {2, 2, 2};
  auto run = [](torch::Tensor x, torch::Tensor w, torch::Tensor b, std::array<int64_t, 3> pool) {
    return [=] { SparseBinaryConv3dLeakyPool(x, w, b, 0.01, pool); };
  };
  ExpectThrowsWith(run(torch::zeros({2, 4, 6, 6}), w, b, pool), "input must be [B, 1, D, H, W]");
  ExpectThrowsWith(run(torch::zeros({2, 2, 4, 6, 6}), w, b, pool), "input must be [B, 1, D, H, W]");
  ExpectThrowsWith(run(x, torch::zeros({4, 2, 3, 3, 3}), b, pool),
                   "weight must be [C, 1, 3, 3, 3]");
  ExpectThrowsWith(run(x, torch::zeros({4, 1, 5, 5, 5}), b, pool),
                   "weight must be [C, 1, 3, 3, 3]");
  ExpectThrowsWith(run(x, w, torch::zeros({3}), pool), "bias must be [4]");
  ExpectThrowsWith(run(x.to(torch::kDouble), w.to(torch::kDouble), b.to(torch::kDouble), pool),
                   "must be float32");
  ExpectThrowsWith([&] { SparseBinaryConv3dLeakyPool(x, w, b, -0.1, pool); },
                   "negative_slope must be in [0, 1]");
  ExpectThrowsWith([&] { SparseBinaryConv3dLeakyPool(x, w, b, 1.5, pool); },
                   "negative_slope must be in [0, 1]");
  ExpectThrowsWith(run(x, w, b, {0, 2, 2}), "pool must be positive");
  ExpectThrowsWith(run(x, w, b, {4, 8, 8}), "at most 128 elements");
  ExpectThrowsWith(run(x, w, b, {2, 8, 2}), "is smaller than the pool");
  ExpectThrowsWith(run(x.clone().requires_grad_(), w, b, pool), "must not require grad");
}

}  // namespace
}  // namespace socnav::common::nn
