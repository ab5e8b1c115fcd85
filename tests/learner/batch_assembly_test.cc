// Batch assembly: shapes and values of real (rebuilt stacks, normalized velocity and goal) and
// imagined items, done = terminal only, and the real/imagined split.
#include "learner/batch_assembly.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "learner/batch_split.h"
#include "sim/state_normalization.h"
#include "tests/learner/learner_test_util.h"

namespace socnav::learner {
namespace {

using testing::MakeImagined;
using testing::MakeSample;
using testing::TinyConfig;

TEST(SplitBatch, RoundsTheRealShareAndFallsBackToRealOnly) {
  EXPECT_EQ(SplitBatch(0.1, 32, true).real, 3u);
  EXPECT_EQ(SplitBatch(0.1, 32, true).imagined, 29u);
  EXPECT_EQ(SplitBatch(0.5, 5, true).real, 3u);  // 2.5 rounds away from zero
  EXPECT_EQ(SplitBatch(0.0, 8, true).real, 0u);
  EXPECT_EQ(SplitBatch(1.0, 8, true).imagined, 0u);
  EXPECT_EQ(SplitBatch(0.1, 32, false).real, 32u);
  EXPECT_EQ(SplitBatch(0.1, 32, false).imagined, 0u);
}

TEST(BatchAssembler, RealItemsCarryRebuiltStacksAndNormalizedState) {
  const config::Config cfg = TinyConfig();
  const BatchAssembler assembler(cfg);
  const std::vector<replay::TransitionSample> real = {MakeSample(cfg, 1, false, false),
                                                      MakeSample(cfg, 6, true, false),
                                                      MakeSample(cfg, 7, false, true)};
  const Td3Batch batch = assembler.Assemble(real, {});

  EXPECT_EQ(batch.imagined_rows, 0);
  EXPECT_EQ(batch.state.laser.sizes(), (torch::IntArrayRef{3, 4, 16, 32}));
  EXPECT_EQ(batch.next_state.laser.sizes(), (torch::IntArrayRef{3, 4, 16, 32}));
  EXPECT_EQ(batch.action.sizes(), (torch::IntArrayRef{3, 2}));
  EXPECT_EQ(batch.reward.sizes(), (torch::IntArrayRef{3, 1}));
  EXPECT_EQ(batch.done.sizes(), (torch::IntArrayRef{3, 1}));

  const sim::ObstacleMapEncoder encoder(cfg.map(), cfg.laser());
  const std::size_t voxels = 4 * 16 * 32;
  for (int i = 0; i < 3; ++i) {
    std::vector<uint8_t> obs(voxels), next(voxels);
    replay::RebuildStacks(real[i], encoder, cfg.laser(), obs.data(), next.data());
    const torch::Tensor expected_obs =
        torch::from_blob(obs.data(), {4, 16, 32}, torch::kUInt8).to(torch::kFloat);
    const torch::Tensor expected_next =
        torch::from_blob(next.data(), {4, 16, 32}, torch::kUInt8).to(torch::kFloat);
    EXPECT_TRUE(torch::equal(batch.state.laser[i], expected_obs)) << i;
    EXPECT_TRUE(torch::equal(batch.next_state.laser[i], expected_next)) << i;
    EXPECT_GT(expected_obs.sum().item<float>(), 0.0f) << i;
    EXPECT_FALSE(torch::equal(expected_obs, expected_next)) << i;
  }

  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  const auto vel = sim::NormalizeVelocity({0.5f, -0.3f}, limits);
  const auto goal = sim::NormalizeGoal({3.0f, 1.0f});
  const auto next_vel = sim::NormalizeVelocity({0.55f, -0.2f}, limits);
  const auto next_goal = sim::NormalizeGoal({2.9f, 1.0f});
  EXPECT_FLOAT_EQ(batch.state.velocity[0][0].item<float>(), vel[0]);
  EXPECT_FLOAT_EQ(batch.state.velocity[0][1].item<float>(), vel[1]);
  EXPECT_FLOAT_EQ(batch.state.goal[1][0].item<float>(), goal[0]);
  EXPECT_FLOAT_EQ(batch.state.goal[1][1].item<float>(), goal[1]);
  EXPECT_FLOAT_EQ(batch.next_state.velocity[2][1].item<float>(), next_vel[1]);
  EXPECT_FLOAT_EQ(batch.next_state.goal[2][0].item<float>(), next_goal[0]);
  EXPECT_FLOAT_EQ(batch.state.velocity[0][0].item<float>(), 0.5f);  // max_v 1
  EXPECT_FLOAT_EQ(batch.action[1][1].item<float>(), -0.75f);
  EXPECT_FLOAT_EQ(batch.reward[1][0].item<float>(), 7.5f);
  // Terminal stops the bootstrap; truncation (time limit) does not.
  EXPECT_EQ(batch.done[0][0].item<float>(), 0.0f);
  EXPECT_EQ(batch.done[1][0].item<float>(), 1.0f);
  EXPECT_EQ(batch.done[2][0].item<float>(), 0.0f);
}

TEST(BatchAssembler, ImaginedItemsFollowTheRealOnesAsTheyAre) {
  const config::Config cfg = TinyConfig();
  const BatchAssembler assembler(cfg);
  const Td3Batch batch =
      assembler.Assemble({MakeSample(cfg, 2, false, false)},
                         {MakeImagined(cfg, 5, false), MakeImagined(cfg, 7, true)});
  ASSERT_EQ(batch.state.laser.size(0), 3);
  EXPECT_EQ(batch.imagined_rows, 2);
  const replay::ImaginedTransitionData m = MakeImagined(cfg, 7, true);
  const torch::Tensor stack =
      torch::from_blob(const_cast<uint8_t*>(m.stack.data()), {4, 16, 32}, torch::kUInt8);
  const torch::Tensor next =
      torch::from_blob(const_cast<uint8_t*>(m.next_stack.data()), {4, 16, 32}, torch::kUInt8);
  EXPECT_TRUE(torch::equal(batch.state.laser[2], stack.to(torch::kFloat)));
  EXPECT_TRUE(torch::equal(batch.next_state.laser[2], next.to(torch::kFloat)));
  EXPECT_FLOAT_EQ(batch.state.velocity[2][1].item<float>(), 0.2f);
  EXPECT_FLOAT_EQ(batch.state.goal[2][0].item<float>(), 0.3f);
  EXPECT_FLOAT_EQ(batch.action[2][0].item<float>(), -0.5f);
  EXPECT_FLOAT_EQ(batch.reward[2][0].item<float>(), -2.0f);
  EXPECT_FLOAT_EQ(batch.next_state.velocity[2][0].item<float>(), 0.7f);
  EXPECT_FLOAT_EQ(batch.next_state.goal[2][1].item<float>(), 0.95f);
  EXPECT_EQ(batch.done[1][0].item<float>(), 0.0f);
  EXPECT_EQ(batch.done[2][0].item<float>(), 1.0f);
}

TEST(BatchAssembler, RejectsWhatItCannotUse) {
  config::Config cfg = TinyConfig();
  const BatchAssembler assembler(cfg);
  EXPECT_THROW(assembler.Assemble({}, {}), std::invalid_argument);
  replay::ImaginedTransitionData small = MakeImagined(cfg, 3, false);
  small.stack.pop_back();
  EXPECT_THROW(assembler.Assemble({}, {small}), std::invalid_argument);
  replay::TransitionSample no_frames = MakeSample(cfg, 1, false, false);
  no_frames.frames.clear();
  EXPECT_THROW(assembler.Assemble({no_frames}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::learner
