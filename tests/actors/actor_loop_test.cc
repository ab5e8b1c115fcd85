// ActorLoop with a fake policy (record layout, flags, versions, warm-up, batching) and with the
// real PolicyActor (shapes, action range).

#include "actors/actor_loop.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstdint>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "actors/torch_policy.h"
#include "common/nn/policy_net.h"
#include "sim/agent_state.h"
#include "sim/crowd_env.h"
#include "tests/actors/actor_test_util.h"

namespace socnav::actors {
namespace {

using testing::CollectingSink;
using testing::SmallConfig;

// A constant action; remembers the size of every batch it was asked for.
class FakePolicy : public Policy {
 public:
  FakePolicy(uint64_t version, Action action) : version_(version), action_(action) {}
  std::vector<Action> Act(const PolicyBatch& batch) override {
    sizes.push_back(batch.size);
    std::size_t laser = 1;
    for (int64_t d : batch.laser_shape) laser *= static_cast<std::size_t>(d);
    EXPECT_EQ(batch.laser.size(), batch.size * laser);
    EXPECT_EQ(batch.velocity.size(), batch.size * 2);
    EXPECT_EQ(batch.goal.size(), batch.size * 2);
    return std::vector<Action>(batch.size, action_);
  }
  uint64_t version() const override { return version_; }

  std::vector<std::size_t> sizes;

 private:
  uint64_t version_;
  Action action_;
};

constexpr Action kAction = {0.2f, -0.3f};

ActorOptions Options(uint32_t worlds, bool all_agents, uint32_t batch_steps = 1) {
  ActorOptions o;
  o.actor_id = 3;
  o.worlds = worlds;
  o.all_agents = all_agents;
  o.batch_steps = batch_steps;
  return o;
}

std::size_t RunningAgents(const ActorLoop& loop, uint32_t worlds) {
  std::size_t n = 0;
  for (uint32_t w = 0; w < worlds; ++w) {
    for (const auto& a : loop.env(w).world().agents()) n += a.status == sim::AgentStatus::kRunning;
  }
  return n;
}

TEST(ActorLoop, RecordsAreContiguousPerEpisode) {
  const config::Config cfg = SmallConfig();
  auto policy = std::make_shared<FakePolicy>(1, kAction);
  CollectingSink sink;
  ActorLoop loop(cfg, Options(2, true, 7), policy, &sink);
  for (int i = 0; i < 130; ++i) loop.Step();  // 50-step episodes: several per world
  loop.Flush();

  std::map<std::tuple<uint32_t, uint32_t, uint64_t>, std::vector<common::StepRecord>> episodes;
  for (const common::StepRecord& r : sink.Records()) {
    EXPECT_EQ(r.actor, 3u);
    EXPECT_EQ(r.scan_mm.size(), cfg.laser().beams());
    episodes[{r.world, r.agent, r.episode}].push_back(r);
  }
  EXPECT_GE(episodes.size(), 2u * 4u * 2u);
  std::size_t finished = 0;
  for (const auto& [key, records] : episodes) {
    for (std::size_t k = 0; k < records.size(); ++k) {
      ASSERT_EQ(records[k].step, k);
      const bool last = k + 1 == records.size();
      if (!last || k == 0) {
        EXPECT_FALSE(records[k].terminal || records[k].truncated);
      }
    }
    const common::StepRecord& end = records.back();
    finished += end.terminal || end.truncated;
  }
  EXPECT_EQ(finished, sink.episodes.size());
  EXPECT_EQ(loop.counters().episodes * 4, sink.episodes.size());
  EXPECT_EQ(loop.counters().env_steps, 2u * 130u);
}

TEST(ActorLoop, MainAgentOnlyByDefault) {
  auto policy = std::make_shared<FakePolicy>(1, kAction);
  CollectingSink sink;
  ActorLoop loop(SmallConfig(), Options(2, false), policy, &sink);
  for (int i = 0; i < 60; ++i) loop.Step();
  for (const common::StepRecord& r : sink.Records()) EXPECT_EQ(r.agent, 0u);
  for (const EpisodeReport& e : sink.episodes) EXPECT_EQ(e.agent, 0u);
  EXPECT_EQ(sink.episodes.size(), loop.counters().episodes);
}

TEST(ActorLoop, FlagsAndRewardsMatchCrowdEnv) {
  const config::Config cfg = SmallConfig();
  auto policy = std::make_shared<FakePolicy>(1, kAction);
  CollectingSink sink;
  ActorLoop loop(cfg, Options(1, true), policy, &sink);

  // The same world stepped by hand with the same seed and commands.
  sim::CrowdEnv env(cfg, DeriveSeed(cfg.run().seed(), 3, 0));
  env.Reset();
  const sim::Velocity command =
      sim::ActionToCommand(kAction[0], kAction[1], sim::LimitsFromConfig(cfg.sim()));
  std::vector<common::StepRecord> expected;
  for (int i = 0; i < 70; ++i) {
    if (env.done()) env.Reset();
    std::vector<sim::Velocity> commands(env.num_agents(), command);
    const auto& steps = env.Step(commands);
    for (uint32_t a = 0; a < steps.size(); ++a) {
      if (!steps[a].active) continue;
      common::StepRecord r;
      r.agent = a;
      r.reward = static_cast<float>(steps[a].reward.total());
      r.terminal = steps[a].terminal;
      r.truncated = steps[a].truncated;
      r.pose = {float(steps[a].obs.odom.x), float(steps[a].obs.odom.y),
                float(steps[a].obs.odom.yaw)};
      expected.push_back(r);
    }
    loop.Step();
  }
  std::vector<common::StepRecord> got;
  for (const common::StepRecord& r : sink.Records()) {
    if (r.step > 0) got.push_back(r);
  }
  ASSERT_EQ(got.size(), expected.size());
  bool any_flag = false;
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].agent, expected[i].agent) << i;
    EXPECT_FLOAT_EQ(got[i].reward, expected[i].reward) << i;
    EXPECT_EQ(got[i].terminal, expected[i].terminal) << i;
    EXPECT_EQ(got[i].truncated, expected[i].truncated) << i;
    EXPECT_EQ(got[i].pose, expected[i].pose) << i;
    EXPECT_EQ(got[i].action, kAction) << i;
    any_flag = any_flag || got[i].terminal || got[i].truncated;
  }
  EXPECT_TRUE(any_flag);
}

TEST(ActorLoop, SwapChangesTheVersionOfLaterRecordsOnly) {
  auto old_policy = std::make_shared<FakePolicy>(3, kAction);
  CollectingSink sink;
  ActorLoop loop(SmallConfig(), Options(2, true), old_policy, &sink);
  for (int i = 0; i < 5; ++i) loop.Step();
  const std::size_t before = sink.batches.size();
  auto new_policy = std::make_shared<FakePolicy>(7, kAction);
  loop.SwapPolicy(new_policy);
  EXPECT_EQ(loop.counters().policy_version, 7u);
  for (int i = 0; i < 5; ++i) loop.Step();
  ASSERT_EQ(sink.batches.size(), before + 5);
  for (std::size_t b = 0; b < sink.batches.size(); ++b) {
    for (const common::StepRecord& r : sink.batches[b]) {
      if (r.step == 0) continue;
      EXPECT_EQ(r.policy_version, b < before ? 3u : 7u) << "batch " << b;
    }
  }
  EXPECT_EQ(old_policy->sizes.size(), 5u);
  EXPECT_EQ(new_policy->sizes.size(), 5u);
}

TEST(ActorLoop, WarmupTakesRandomActionsWithoutThePolicy) {
  ActorOptions options = Options(2, true);
  options.warmup_steps = 10;  // env steps: 5 loop steps of 2 worlds
  auto policy = std::make_shared<FakePolicy>(1, kAction);
  CollectingSink sink;
  ActorLoop loop(SmallConfig(), options, policy, &sink);
  for (int i = 0; i < 5; ++i) loop.Step();
  EXPECT_TRUE(policy->sizes.empty());
  bool varied = false;
  for (const common::StepRecord& r : sink.Records()) {
    if (r.step == 0) continue;
    for (float a : r.action) {
      EXPECT_GE(a, -1.0f);
      EXPECT_LE(a, 1.0f);
    }
    varied = varied || r.action != kAction;
  }
  EXPECT_TRUE(varied);
  loop.Step();
  EXPECT_EQ(policy->sizes.size(), 1u);
}

TEST(ActorLoop, OneBatchedCallPerStepOverAllRunningAgents) {
  auto policy = std::make_shared<FakePolicy>(1, kAction);
  CollectingSink sink;
  ActorLoop loop(SmallConfig(), Options(2, false, 5), policy, &sink);
  std::vector<std::size_t> expected;
  for (int i = 0; i < 60; ++i) {
    expected.push_back(RunningAgents(loop, 2));
    loop.Step();
  }
  EXPECT_EQ(policy->sizes, expected);
  EXPECT_EQ(expected.front(), 8u);
  EXPECT_EQ(sink.batches.size(), 12u);
}

TEST(ActorLoop, RealPolicyGivesActionsInRange) {
  config::Config cfg = SmallConfig();
  cfg.mutable_td3()->set_exploration_noise_start(0.5);
  cfg.mutable_td3()->set_exploration_noise_end(0.5);
  torch::manual_seed(1);
  auto net = std::make_shared<common::nn::PolicyActor>(cfg);
  CollectingSink sink;
  ActorLoop loop(cfg, Options(2, true), std::make_shared<TorchPolicy>(net, 4, torch::kCPU), &sink);
  for (int i = 0; i < 8; ++i) loop.Step();
  const auto records = sink.Records();
  EXPECT_GT(records.size(), 8u * 2u);  // k = 0 of 8 agents, then one per running agent and step
  for (const common::StepRecord& r : records) {
    EXPECT_EQ(r.scan_mm.size(), cfg.laser().beams());
    if (r.step == 0) continue;
    EXPECT_EQ(r.policy_version, 4u);
    for (float a : r.action) {
      EXPECT_GE(a, -1.0f);
      EXPECT_LE(a, 1.0f);
    }
  }
}

}  // namespace
}  // namespace socnav::actors
