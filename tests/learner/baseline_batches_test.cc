// The paper's baselines through the learner: for the two non-map encoders (MNDS angle-range,
// FDMCA raw scans) an observation the learner rebuilds from a replay sample equals, bit for bit,
// what the actor fed its policy; imagined items and model-based ratios are refused with them;
// and a few TD3 updates on batches of real samples run for each of the three encoders.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "actors/actor_loop.h"
#include "common/nn/policy_net.h"
#include "learner/batch_assembly.h"
#include "learner/learner.h"
#include "learner/td3.h"
#include "replay/env_table.h"
#include "tests/actors/actor_test_util.h"
#include "tests/learner/learner_test_util.h"

namespace socnav::learner {
namespace {

using Key = std::tuple<uint32_t, uint64_t, uint32_t>;  // agent, episode, step

// Drives forward and turns a little, whatever it sees.
class SteadyPolicy : public actors::Policy {
 public:
  std::vector<actors::Action> Act(const actors::PolicyBatch& batch) override {
    return std::vector<actors::Action>(batch.size, actors::Action{0.6f, 0.3f});
  }
  uint64_t version() const override { return 1; }
};

// Keeps every stack the actor encodes, by the record it was encoded from.
class StackKeeper : public actors::StackObserver {
 public:
  void OnStack(const actors::StackId& id, const float* stack, std::size_t size) override {
    stacks[{id.agent, id.episode, id.step}].assign(stack, stack + size);
  }
  std::map<Key, std::vector<float>> stacks;
};

class BaselineObservations : public ::testing::TestWithParam<config::EncoderKind> {};

TEST_P(BaselineObservations, TheLearnerRebuildsWhatTheActorFedItsPolicy) {
  config::Config cfg = actors::testing::SmallConfig();
  cfg.mutable_encoder()->set_kind(GetParam());
  cfg.mutable_encoder()->set_raw_frames(3);  // fewer than map.frames = 4: the newest 3 of them
  cfg.mutable_encoder()->set_angle_bins(90);
  StackKeeper keeper;
  actors::testing::CollectingSink sink;
  actors::ActorOptions options;
  options.worlds = 1;
  options.all_agents = true;
  options.batch_steps = 5;
  options.stack_observer = &keeper;
  actors::ActorLoop loop(cfg, options, std::make_shared<SteadyPolicy>(), &sink);
  for (int i = 0; i < 60; ++i) loop.Step();
  loop.Flush();

  replay::TableOptions table_options;
  table_options.name = "env";
  replay::EnvTable table(table_options, cfg.laser().beams(), cfg.map().frames());
  const std::size_t transitions = table.Insert(sink.Records(), 0);
  ASSERT_GT(transitions, 8u * cfg.map().frames()) << "too few transitions to cover full windows";

  const BatchAssembler assembler(cfg);
  const std::size_t size = sim::MakeEncoder(cfg)->shape()[0] * sim::MakeEncoder(cfg)->shape()[1];
  std::size_t compared_obs = 0, compared_next = 0, deep = 0;
  for (uint64_t key = 0; key < transitions; ++key) {
    const replay::TransitionSample s = table.Get(key);
    const Td3Batch batch = assembler.Assemble({s}, {});
    ASSERT_EQ(static_cast<std::size_t>(batch.state.laser.numel()), size);
    const auto obs = keeper.stacks.find({s.agent, s.episode, s.step - 1});
    ASSERT_NE(obs, keeper.stacks.end()) << "the actor acted on every record but the last";
    EXPECT_EQ(
        std::memcmp(batch.state.laser.data_ptr<float>(), obs->second.data(), size * sizeof(float)),
        0)
        << "obs of agent " << s.agent << " episode " << s.episode << " step " << s.step;
    ++compared_obs;
    // The newest record of an episode ends it: the actor never acted on it.
    const auto next = keeper.stacks.find({s.agent, s.episode, s.step});
    if (next == keeper.stacks.end()) continue;
    EXPECT_EQ(std::memcmp(batch.next_state.laser.data_ptr<float>(), next->second.data(),
                          size * sizeof(float)),
              0)
        << "next obs of agent " << s.agent << " episode " << s.episode << " step " << s.step;
    ++compared_next;
    if (s.step > cfg.map().frames()) ++deep;
    // Not a constant: the observation holds returns (values below 1 = range_max).
    EXPECT_LT(batch.next_state.laser.min().item<float>(), 1.0f);
  }
  EXPECT_EQ(compared_obs, transitions);
  EXPECT_GT(compared_next, transitions / 2);
  EXPECT_GT(deep, 0u) << "no window past the episode start";
}

INSTANTIATE_TEST_SUITE_P(Encoders, BaselineObservations,
                         ::testing::Values(config::ANGLE_RANGE, config::RAW_SCANS));

TEST(BaselineBatches, NonMapEncodersRefuseImaginedItemsAndModelRatios) {
  config::Config cfg = testing::TinyConfig();
  cfg.mutable_encoder()->set_kind(config::RAW_SCANS);
  const BatchAssembler assembler(cfg);
  try {
    assembler.Assemble({testing::MakeSample(cfg, 2, false, false)},
                       {testing::MakeImagined(cfg, 3, false)});
    FAIL() << "imagined items with RAW_SCANS were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("non-map encoder"), std::string::npos) << e.what();
  }
  cfg.mutable_mbpo()->set_real_ratio(0.5);
  try {
    CheckLearnerConfig(cfg);
    FAIL() << "real_ratio 0.5 with RAW_SCANS was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("real_ratio"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("RAW_SCANS"), std::string::npos) << e.what();
  }
  cfg.mutable_mbpo()->set_real_ratio(1.0);
  EXPECT_NO_THROW(CheckLearnerConfig(cfg));
  cfg.mutable_encoder()->set_raw_frames(cfg.map().frames() + 1);  // more than a sample holds
  EXPECT_THROW(BatchAssembler{cfg}, std::invalid_argument);
  EXPECT_THROW(CheckLearnerConfig(cfg), std::invalid_argument);
  config::Config map = testing::TinyConfig();
  map.mutable_mbpo()->set_real_ratio(0.1);
  EXPECT_NO_THROW(CheckLearnerConfig(map));
}

class TrunksInTd3 : public ::testing::TestWithParam<config::EncoderKind> {};

TEST_P(TrunksInTd3, AFewUpdatesOnAssembledRealSamplesRun) {
  torch::manual_seed(3);
  config::Config cfg = testing::TinyConfig();
  cfg.mutable_map()->set_frames(5);  // the angle-range trunk needs 5 rows
  cfg.mutable_encoder()->set_kind(GetParam());
  cfg.mutable_encoder()->set_angle_bins(60);
  cfg.mutable_td3()->set_policy_delay(1);
  const BatchAssembler assembler(cfg);
  std::vector<replay::TransitionSample> real;
  for (uint32_t k = 1; k <= 8; ++k) real.push_back(testing::MakeSample(cfg, k, k == 8, false));
  const Td3Batch batch = assembler.Assemble(real, {});
  std::vector<int64_t> want{8};
  for (const int64_t d : common::nn::LaserShape(cfg)) want.push_back(d);
  ASSERT_EQ(batch.state.laser.sizes(), torch::IntArrayRef(want));

  Td3 td3(
      cfg.td3(), [&] { return std::make_shared<common::nn::PolicyActor>(cfg); },
      [&] { return std::make_shared<common::nn::PolicyCritic>(cfg); }, torch::kCPU);
  std::vector<torch::Tensor> before;
  for (const torch::Tensor& p : td3.actor()->parameters()) before.push_back(p.detach().clone());
  bool actor_updated = false;
  for (int i = 0; i < 3; ++i) {
    const Td3UpdateStats stats = td3.Update(batch);
    EXPECT_TRUE(std::isfinite(stats.critic_loss)) << i;
    if (stats.actor_loss) {
      EXPECT_TRUE(std::isfinite(*stats.actor_loss)) << i;
      actor_updated = true;
    }
  }
  EXPECT_EQ(td3.updates(), 3u);
  EXPECT_EQ(td3.skipped(), 0u);
  EXPECT_TRUE(actor_updated);
  bool changed = false;
  const auto after = td3.actor()->parameters();
  for (std::size_t i = 0; i < after.size(); ++i) changed |= !torch::equal(after[i], before[i]);
  EXPECT_TRUE(changed) << "TD3 left the actor as it was";
}

INSTANTIATE_TEST_SUITE_P(Encoders, TrunksInTd3,
                         ::testing::Values(config::OBSTACLE_MAP, config::ANGLE_RANGE,
                                           config::RAW_SCANS));

}  // namespace
}  // namespace socnav::learner
