#include "common/nn/policy_net.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "common/nn/compute.h"
#include "common/nn/conv_leaky_pool3d.h"

namespace socnav::common::nn {
namespace {

// Parameters of Linear(in, out) and of a convolution with `taps` kernel taps.
int64_t Lin(int64_t in, int64_t out) { return in * out + out; }
int64_t Conv(int64_t in, int64_t out, int64_t taps) { return in * out * taps + out; }

// Hand counts for the default config (DESIGN §5), from the layer sizes.
// 3D-CNN: [1,10,80,160] -> pool(2,2,2) [4,5,40,80] -> [8,5,20,40] -> [16,5,10,20] -> [32,5,5,10].
const int64_t kObstacleTrunk = Conv(1, 4, 27) + Conv(4, 8, 27) + Conv(8, 16, 27) +
                               Conv(16, 32, 27) + Lin(32 * 5 * 5 * 10, 256) + Lin(256, 256);
// Conv1d over [3, 360]: k5 s2 -> 178, k3 s2 -> 88.
const int64_t kRawTrunk = Conv(3, 32, 5) + Conv(32, 32, 3) + Lin(32 * 88, 256) + Lin(256, 256);
// Conv2d over [1, 10, 360]: k(3,5) s2 p(1,0) -> [5, 178], k3 s2 -> [2, 88], k(2,1) -> [1, 88].
const int64_t kAngleTrunk =
    Conv(1, 32, 15) + Conv(32, 32, 9) + Conv(32, 32, 2) + Lin(32 * 88, 256) + Lin(256, 256);
const int64_t kActorHead = 2 * Lin(2, 32) + Lin(256 + 2 * 32, 256) + Lin(256, 64) + Lin(64, 2);
const int64_t kCriticHead = 3 * Lin(2, 32) + Lin(256 + 3 * 32, 256) + Lin(256, 64) + Lin(64, 1);

config::Config WithKind(config::EncoderKind kind) {
  config::Config cfg;
  cfg.mutable_encoder()->set_kind(kind);
  return cfg;
}

// A batch of B random states: binary laser maps at ~3 % density for OBSTACLE_MAP, uniform
// [0, 1] otherwise.
PolicyInput RandomInput(const config::Config& cfg, int64_t b) {
  std::vector<int64_t> shape = LaserShape(cfg);
  shape.insert(shape.begin(), b);
  torch::Tensor laser = cfg.encoder().kind() == config::OBSTACLE_MAP
                            ? (torch::rand(shape) < 0.03).to(torch::kFloat)
                            : torch::rand(shape);
  return {laser, torch::rand({b, 2}), torch::rand({b, 2})};
}

// Success when every parameter of `net` has a defined, non-zero gradient; else names each one
// that has not.
::testing::AssertionResult AllGradsNonZero(const torch::nn::Module& net) {
  std::string missing;
  for (const auto& item : net.named_parameters()) {
    const torch::Tensor& grad = item.value().grad();
    if (!grad.defined()) {
      missing += " " + item.key() + " (no gradient)";
    } else if (!(grad.norm().item<double>() > 0.0)) {
      missing += " " + item.key() + " (zero gradient)";
    }
  }
  if (missing.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "parameters without a gradient:" << missing;
}

TEST(PolicyNetTest, ParameterCountsOfTheDefaultConfig) {
  torch::manual_seed(1);
  const config::Config cfg;
  const int64_t obstacle = ParameterCount(*MakeLaserTrunk(cfg));
  const int64_t raw = ParameterCount(*MakeLaserTrunk(WithKind(config::RAW_SCANS)));
  const int64_t angle = ParameterCount(*MakeLaserTrunk(WithKind(config::ANGLE_RANGE)));
  const int64_t actor = ParameterCount(PolicyActor(cfg));
  const int64_t critic = ParameterCount(PolicyCritic(cfg));
  std::printf(
      "parameters: obstacle-map trunk %lld, raw-scan trunk %lld, angle-range trunk %lld,"
      " actor %lld, critic %lld\n",
      static_cast<long long>(obstacle), static_cast<long long>(raw), static_cast<long long>(angle),
      static_cast<long long>(actor), static_cast<long long>(critic));
  EXPECT_EQ(obstacle, kObstacleTrunk);
  EXPECT_EQ(obstacle, 2132360);
  EXPECT_EQ(raw, kRawTrunk);
  EXPECT_EQ(raw, 790560);
  EXPECT_EQ(angle, kAngleTrunk);
  EXPECT_EQ(angle, 798784);
  EXPECT_EQ(actor, kObstacleTrunk + kActorHead);
  EXPECT_EQ(actor, 2231306);
  EXPECT_EQ(critic, kObstacleTrunk + kCriticHead);
  EXPECT_EQ(critic, 2239529);
  EXPECT_EQ(ParameterCount(PolicyActor(WithKind(config::RAW_SCANS))), kRawTrunk + kActorHead);
  EXPECT_EQ(ParameterCount(PolicyCritic(WithKind(config::ANGLE_RANGE))), kAngleTrunk + kCriticHead);
}

TEST(PolicyNetTest, ThreeDepthPooledBlocksFlattenTheSeedsSixteenHundredFeatures) {
  // The seed's policy.py: depth 10 -> 5 -> 2 -> 1 -> 1, flattening 32 x 1 x 5 x 10 = 1600.
  config::Config cfg;
  cfg.mutable_policy()->set_depth_pooled_blocks(3);
  const int64_t trunk = Conv(1, 4, 27) + Conv(4, 8, 27) + Conv(8, 16, 27) + Conv(16, 32, 27) +
                        Lin(1600, 256) + Lin(256, 256);
  EXPECT_EQ(ParameterCount(*MakeLaserTrunk(cfg)), trunk);
  PolicyActor actor(cfg);
  EXPECT_EQ(ParameterCount(actor), trunk + kActorHead);
  EXPECT_NE(ArchitectureId(cfg).find(":depthpool-3"), std::string::npos);
  PolicyInput input{torch::zeros({2, 10, 80, 160}), torch::zeros({2, 2}), torch::zeros({2, 2})};
  EXPECT_EQ(actor.forward(input).sizes(), (std::vector<int64_t>{2, 2}));
}

TEST(PolicyNetTest, FirstBlockIsANamedConv3dForTheSparseDropIn) {
  const auto trunk = MakeLaserTrunk(config::Config());
  const auto params = trunk->named_parameters();
  ASSERT_TRUE(params.contains("block1.conv.weight"));
  ASSERT_TRUE(params.contains("block1.conv.bias"));
  EXPECT_EQ(params["block1.conv.weight"].sizes(), torch::IntArrayRef({4, 1, 3, 3, 3}));
  EXPECT_EQ(params["block4.conv.weight"].sizes(), torch::IntArrayRef({32, 16, 3, 3, 3}));
}

class EveryEncoderTest : public ::testing::TestWithParam<config::EncoderKind> {};

TEST_P(EveryEncoderTest, ShapesAndRanges) {
  torch::manual_seed(2);
  const config::Config cfg = WithKind(GetParam());
  const PolicyInput in = RandomInput(cfg, 3);
  auto trunk = MakeLaserTrunk(cfg);
  EXPECT_EQ(trunk->forward(in.laser).sizes(), torch::IntArrayRef({3, 256}));
  PolicyActor actor(cfg);
  const torch::Tensor a = actor.forward(in);
  EXPECT_EQ(a.sizes(), torch::IntArrayRef({3, 2}));
  EXPECT_LE(a.abs().max().item<float>(), 1.0f);
  PolicyCritic critic(cfg);
  EXPECT_EQ(critic.forward(in, a).sizes(), torch::IntArrayRef({3, 1}));
}

TEST_P(EveryEncoderTest, GradientsReachEveryParameter) {
  torch::manual_seed(3);
  const config::Config cfg = WithKind(GetParam());
  const PolicyInput in = RandomInput(cfg, 2);
  PolicyActor actor(cfg);
  actor.forward(in).sum().backward();
  EXPECT_TRUE(AllGradsNonZero(actor)) << "actor";
  PolicyCritic critic(cfg);
  critic.forward(in, torch::rand({2, 2}) * 2 - 1).sum().backward();
  EXPECT_TRUE(AllGradsNonZero(critic)) << "critic";
}

INSTANTIATE_TEST_SUITE_P(Kinds, EveryEncoderTest,
                         ::testing::Values(config::OBSTACLE_MAP, config::RAW_SCANS,
                                           config::ANGLE_RANGE));

TEST(PolicyNetTest, TwinCriticsAreSeparateNetworks) {
  const config::Config cfg = WithKind(config::RAW_SCANS);
  torch::manual_seed(4);
  PolicyCritic c1(cfg), c2(cfg);
  const PolicyInput in = RandomInput(cfg, 2);
  const torch::Tensor a = torch::zeros({2, 2});
  EXPECT_FALSE(torch::allclose(c1.forward(in, a), c2.forward(in, a)));
}

// Output, input gradient and parameter gradients of `f` on x with a fixed upstream gradient.
std::vector<torch::Tensor> OutputAndGrads(const std::function<torch::Tensor()>& f,
                                          const torch::Tensor& x, ConvLeakyPool3d& block) {
  block->zero_grad();
  x.mutable_grad() = torch::Tensor();
  const torch::Tensor y = f();
  torch::manual_seed(11);
  (y * torch::randn_like(y)).sum().backward();
  return {y.detach(), x.grad().clone(), block->conv->weight.grad().clone(),
          block->conv->bias.grad().clone()};
}

TEST(PolicyNetTest, FusedPoolBlockEqualsTheDenseComposition) {
  torch::manual_seed(12);
  ConvLeakyPool3d block(4, 8, 0.01, std::vector<int64_t>{1, 2, 2});
  // Binary input: many equal maxima (ties) and negative maxima; odd sizes drop a row and column.
  const torch::Tensor x =
      (torch::rand({2, 4, 3, 7, 9}) < 0.2).to(torch::kFloat).set_requires_grad(true);
  const auto fused = OutputAndGrads([&] { return block(x); }, x, block);
  const auto dense = OutputAndGrads(
      [&] {
        return torch::leaky_relu(torch::max_pool3d(block->conv(x), {1, 2, 2}, {1, 2, 2}), 0.01);
      },
      x, block);
  EXPECT_EQ(fused[0].sizes(), torch::IntArrayRef({2, 8, 3, 3, 4}));
  EXPECT_GT((fused[0] < 0).sum().item<int64_t>(), 0);
  for (std::size_t i = 0; i < fused.size(); ++i) {
    EXPECT_TRUE(torch::allclose(fused[i], dense[i], 1e-5, 1e-5))
        << "tensor " << i << ": max diff " << (fused[i] - dense[i]).abs().max().item<float>();
  }
}

// ConvLeakyPool122(x, weight, bias) against conv3d -> max_pool3d -> leaky_relu: the values
// (of `expected_sizes`) and the gradients of `inputs` (some of x, weight, bias) to 1e-5.
void ExpectFusedEqualsDense(const torch::Tensor& x, const torch::Tensor& weight,
                            const torch::Tensor& bias, double slope, int64_t groups,
                            torch::IntArrayRef expected_sizes,
                            const std::vector<torch::Tensor>& inputs) {
  const torch::Tensor fused = ConvLeakyPool122(x, weight, bias, slope, groups);
  const torch::Tensor dense = torch::leaky_relu(
      torch::max_pool3d(torch::conv3d(x, weight, bias, 1, 1, 1, groups), {1, 2, 2}, {1, 2, 2}),
      slope);
  ASSERT_EQ(fused.sizes(), expected_sizes);
  EXPECT_TRUE(torch::allclose(fused, dense, 1e-5, 1e-5));
  const torch::Tensor upstream = torch::randn_like(dense);
  const auto fused_grads = torch::autograd::grad({fused}, inputs, {upstream});
  const auto dense_grads = torch::autograd::grad({dense}, inputs, {upstream});
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    EXPECT_TRUE(torch::allclose(fused_grads[i], dense_grads[i], 1e-5, 1e-5))
        << "gradient " << i << ": max diff "
        << (fused_grads[i] - dense_grads[i]).abs().max().item<float>();
  }
}

struct ConvPoolCase {
  int64_t group_in, group_out, groups;
  double slope;
  bool input_grad;
};

// ConvLeakyPool122 against conv3d -> max_pool3d -> leaky_relu: values, input, weight and bias
// gradients, for the vectorized group widths (4, 8, 16), the scalar one (3), groups and slopes.
class ConvLeakyPool122Test : public ::testing::TestWithParam<ConvPoolCase> {};

TEST_P(ConvLeakyPool122Test, EqualsTheDenseComposition) {
  const ConvPoolCase c = GetParam();
  torch::manual_seed(21);
  // Binary input: ties among the pooled maxima; odd sizes drop a row and a column.
  const torch::Tensor x = (torch::rand({3, c.group_in * c.groups, 3, 7, 9}) < 0.3)
                              .to(torch::kFloat)
                              .set_requires_grad(c.input_grad);
  const torch::Tensor weight =
      (torch::randn({c.group_out * c.groups, c.group_in, 3, 3, 3}) * 0.3).set_requires_grad(true);
  const torch::Tensor bias = (torch::randn({c.group_out * c.groups}) * 0.1).set_requires_grad(true);
  std::vector<torch::Tensor> inputs = {weight, bias};
  if (c.input_grad) inputs.push_back(x);
  ExpectFusedEqualsDense(x, weight, bias, c.slope, c.groups, {3, c.group_out * c.groups, 3, 3, 4},
                         inputs);
}

INSTANTIATE_TEST_SUITE_P(
    Widths, ConvLeakyPool122Test,
    ::testing::Values(ConvPoolCase{4, 8, 1, 0.01, true}, ConvPoolCase{4, 8, 2, 0.01, true},
                      ConvPoolCase{8, 16, 2, 0.0, true}, ConvPoolCase{16, 4, 2, 1.0, true},
                      ConvPoolCase{3, 5, 2, 0.2, true}, ConvPoolCase{8, 3, 1, 0.01, false}));

// Rows wider than one vector of conv outputs (37 columns: three vectors, the last partly used,
// and pooled rows in two chunks), an odd height and channel counts that leave the last block of
// output channels partly empty.
TEST(ConvLeakyPool122Test, WideRowsAndPartialChannelBlocksEqualTheDenseComposition) {
  torch::manual_seed(22);
  const torch::Tensor x =
      (torch::rand({2, 6, 2, 5, 37}) < 0.3).to(torch::kFloat).set_requires_grad(true);
  const torch::Tensor weight = (torch::randn({24, 3, 3, 3, 3}) * 0.3).set_requires_grad(true);
  const torch::Tensor bias = (torch::randn({24}) * 0.1).set_requires_grad(true);
  ExpectFusedEqualsDense(x, weight, bias, 0.01, 2, {2, 24, 2, 2, 18}, {weight, bias, x});
}

// Pooled rows at least kWideRow (32) wide are pooled in place, narrower ones plane by plane from
// gathered rows: 67 columns (33 pooled, the last input column dropped) take the in-place path.
TEST(ConvLeakyPool122Test, RowsPooledInPlaceEqualTheDenseComposition) {
  torch::manual_seed(23);
  const torch::Tensor x =
      (torch::rand({2, 2, 2, 4, 67}) < 0.3).to(torch::kFloat).set_requires_grad(true);
  const torch::Tensor weight = (torch::randn({4, 2, 3, 3, 3}) * 0.3).set_requires_grad(true);
  const torch::Tensor bias = (torch::randn({4}) * 0.1).set_requires_grad(true);
  ExpectFusedEqualsDense(x, weight, bias, 0.01, 1, {2, 4, 2, 2, 33}, {weight, bias, x});
}

TEST(ConvLeakyPool122Test, NaNsPropagateAndBadArgumentsThrow) {
  torch::Tensor x = torch::zeros({1, 4, 1, 2, 2});
  x[0][1][0][1][0] = std::nanf("");
  const torch::Tensor weight = torch::ones({2, 2, 3, 3, 3});
  const torch::Tensor out = ConvLeakyPool122(x, weight, torch::zeros({2}), 0.01, 2);
  EXPECT_TRUE(std::isnan(out[0][0].item<float>()));  // the group that reads the NaN
  EXPECT_EQ(out[0][1].item<float>(), 0.0f);
  EXPECT_THROW(ConvLeakyPool122(x, weight, torch::zeros({2}), 0.01, 3), c10::Error);
  EXPECT_THROW(ConvLeakyPool122(x, weight, torch::zeros({2}), -0.5, 2), c10::Error);
  EXPECT_THROW(ConvLeakyPool122(x, torch::ones({2, 2, 3, 3, 1}), torch::zeros({2}), 0.01, 2),
               c10::Error);
}

// A small obstacle map (4 frames of 16 x 32) so that the twin tests stay quick under ASan.
config::Config SmallMap(bool sparse_first_layer) {
  config::Config cfg;
  cfg.mutable_map()->set_frames(4);
  cfg.mutable_map()->set_rows(16);
  cfg.mutable_map()->set_cols(32);
  cfg.mutable_policy()->set_sparse_first_layer(sparse_first_layer);
  return cfg;
}

// Q values and every parameter gradient of both critics, by ForwardTwin or one at a time.
std::vector<torch::Tensor> TwinOutputsAndGrads(PolicyCritic& c1, PolicyCritic& c2,
                                               const PolicyInput& in, const torch::Tensor& a,
                                               bool fused) {
  c1.zero_grad();
  c2.zero_grad();
  std::array<torch::Tensor, 2> q;
  if (fused) {
    q = c1.ForwardTwin(c2, in, a);
  } else {
    q = {c1.forward(in, a), c2.forward(in, a)};
  }
  (q[0].square().sum() + 3.0 * q[1].sum()).backward();
  std::vector<torch::Tensor> out = {q[0].detach(), q[1].detach()};
  for (const auto* net : {&c1, &c2}) {
    for (const auto& p : net->parameters()) out.push_back(p.grad().clone());
  }
  return out;
}

class PolicyNetTwinTest : public ::testing::TestWithParam<bool> {};

TEST_P(PolicyNetTwinTest, FusedTwinEqualsTwoSeparateCritics) {
  torch::manual_seed(5);
  const config::Config cfg = SmallMap(GetParam());
  PolicyCritic c1(cfg), c2(cfg);
  const PolicyInput in = RandomInput(cfg, 3);
  const torch::Tensor a = torch::rand({3, 2}) * 2 - 1;
  const auto fused = TwinOutputsAndGrads(c1, c2, in, a, true);
  const auto separate = TwinOutputsAndGrads(c1, c2, in, a, false);
  ASSERT_EQ(fused.size(), separate.size());
  EXPECT_FALSE(torch::allclose(fused[0], fused[1]));
  for (std::size_t i = 0; i < fused.size(); ++i) {
    EXPECT_TRUE(torch::allclose(fused[i], separate[i], 1e-5, 1e-5))
        << "tensor " << i << ": max diff " << (fused[i] - separate[i]).abs().max().item<float>();
  }
}

INSTANTIATE_TEST_SUITE_P(FirstLayer, PolicyNetTwinTest, ::testing::Values(true, false),
                         [](const auto& info) { return info.param ? "Sparse" : "Dense"; });

TEST(PolicyNetTest, TwinOfOtherTrunksRunsThemSeparately) {
  torch::manual_seed(6);
  const config::Config cfg = WithKind(config::RAW_SCANS);
  PolicyCritic c1(cfg), c2(cfg);
  const PolicyInput in = RandomInput(cfg, 2);
  const torch::Tensor a = torch::zeros({2, 2});
  const auto q = c1.ForwardTwin(c2, in, a);
  EXPECT_TRUE(torch::equal(q[0], c1.forward(in, a)));
  EXPECT_TRUE(torch::equal(q[1], c2.forward(in, a)));
}

TEST(PolicyNetTest, RejectsMismatchedInputs) {
  const config::Config cfg = WithKind(config::RAW_SCANS);
  PolicyActor actor(cfg);
  PolicyInput in = RandomInput(cfg, 2);
  in.goal = torch::rand({3, 2});
  EXPECT_THROW(actor.forward(in), std::invalid_argument);
}

TEST(PolicyNetTest, TooSmallMapIsAClearError) {
  config::Config cfg;
  cfg.mutable_map()->set_rows(8);
  EXPECT_THROW(MakeLaserTrunk(cfg), std::invalid_argument);
}

TEST(PolicyNetTest, ArchitectureIdNamesKindAndSizes) {
  const config::Config cfg;
  const std::string id = ArchitectureId(cfg);
  EXPECT_EQ(id,
            "obstacle_map:in-10-80-160:conv3d-4-8-16-32:trunk-256:embed-32:head-64:"
            "slope-0.01:act-2");
  EXPECT_NE(ArchitectureId(WithKind(config::RAW_SCANS)), id);
  config::Config wider;
  wider.mutable_policy()->set_head_hidden(128);
  EXPECT_NE(ArchitectureId(wider), id);
}

TEST(ComputeTest, CpuByDefaultAndClearErrors) {
  config::ComputeConfig compute;
  compute.set_intra_op_threads(1);
  EXPECT_EQ(ApplyComputeConfig(compute), torch::Device(torch::kCPU));
  EXPECT_EQ(torch::get_num_threads(), 1);
  compute.set_device("tpu");
  EXPECT_THROW(ApplyComputeConfig(compute), std::runtime_error);
  compute.set_device("cuda");
  if (!torch::cuda::is_available()) {
    EXPECT_THROW(ApplyComputeConfig(compute), std::runtime_error);
  }
}

}  // namespace
}  // namespace socnav::common::nn
