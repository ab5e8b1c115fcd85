#include "common/policy_net.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "common/compute.h"

namespace socnav::common {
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

void ExpectAllGradsNonZero(const torch::nn::Module& net, const std::string& what) {
  for (const auto& item : net.named_parameters()) {
    const torch::Tensor& grad = item.value().grad();
    ASSERT_TRUE(grad.defined()) << what << " " << item.key();
    EXPECT_GT(grad.norm().item<double>(), 0.0) << what << " " << item.key();
  }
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
  ExpectAllGradsNonZero(actor, "actor");
  PolicyCritic critic(cfg);
  critic.forward(in, torch::rand({2, 2}) * 2 - 1).sum().backward();
  ExpectAllGradsNonZero(critic, "critic");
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

TEST(PolicyNetTest, ActionsMapToCommandsBySimKinematics) {
  const sim::VelocityLimits limits;
  const auto cmds = ActionsToCommands(torch::tensor({{-1.0f, 0.0f}, {1.0f, -1.0f}}), limits);
  ASSERT_EQ(cmds.size(), 2u);
  EXPECT_DOUBLE_EQ(cmds[0].v, 0.0);
  EXPECT_DOUBLE_EQ(cmds[0].w, 0.0);
  EXPECT_DOUBLE_EQ(cmds[1].v, 1.0);
  EXPECT_DOUBLE_EQ(cmds[1].w, -1.5);
  EXPECT_THROW(ActionsToCommands(torch::zeros({2, 3}), limits), std::invalid_argument);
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
}  // namespace socnav::common
