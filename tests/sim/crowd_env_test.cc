#include "sim/crowd_env.h"

#include <gtest/gtest.h>

#include <cstring>

#include "common/config_loader.h"
#include "sim/scripted_policy.h"

namespace socnav::sim {
namespace {

config::Config Smoke() {
  return common::LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/smoke.textproto");
}

// Runs one goal-seeking episode and returns every scan and reward concatenated.
std::vector<double> Trace(const config::Config& cfg, uint64_t seed, config::ScenarioKind kind) {
  CrowdEnv env(cfg, seed);
  env.Reset(kind);
  const VelocityLimits limits = LimitsFromConfig(cfg.sim());
  std::vector<double> trace;
  std::vector<Velocity> commands(env.num_agents());
  while (!env.done()) {
    for (std::size_t i = 0; i < env.num_agents(); ++i) {
      commands[i] = GoalSeekingCommand(env.observation(i), cfg.laser(), limits);
    }
    for (const AgentStep& s : env.Step(commands)) {
      trace.insert(trace.end(), s.obs.scan.begin(), s.obs.scan.end());
      trace.push_back(s.reward.total());
      trace.push_back(s.obs.odom.x);
      trace.push_back(s.obs.odom.yaw);
    }
  }
  return trace;
}

TEST(CrowdEnv, SameSeedGivesBitIdenticalEpisodes) {
  config::Config cfg = Smoke();
  cfg.mutable_laser()->set_noise_std_m(0.01);
  for (config::ScenarioKind kind :
       {config::PASSING, config::TOWARDS, config::CROSSING, config::RANDOM}) {
    const std::vector<double> a = Trace(cfg, 11, kind);
    const std::vector<double> b = Trace(cfg, 11, kind);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
    EXPECT_NE(a, Trace(cfg, 12, kind));
  }
}

TEST(CrowdEnv, FlagsRewardsAndHistoryFollowTheWorld) {
  const config::Config cfg = Smoke();
  CrowdEnv env(cfg, 3);
  env.Reset(config::RANDOM);
  const VelocityLimits limits = LimitsFromConfig(cfg.sim());
  std::vector<Velocity> commands(env.num_agents());
  std::vector<int> endings(env.num_agents(), 0);
  std::size_t steps = 0;
  while (!env.done()) {
    for (std::size_t i = 0; i < env.num_agents(); ++i) {
      commands[i] = GoalSeekingCommand(env.observation(i), cfg.laser(), limits);
    }
    const std::vector<AgentStep>& out = env.Step(commands);
    ++steps;
    for (std::size_t i = 0; i < out.size(); ++i) {
      const AgentStatus status = env.world().agents()[i].status;
      if (!out[i].active) {
        EXPECT_EQ(out[i].reward.total(), 0.0);
        continue;
      }
      EXPECT_EQ(out[i].terminal,
                status == AgentStatus::kArrived || status == AgentStatus::kCollided);
      EXPECT_EQ(out[i].truncated, status == AgentStatus::kTimedOut);
      if (out[i].terminal || out[i].truncated) ++endings[i];
      if (status == AgentStatus::kArrived) {
        EXPECT_EQ(out[i].reward.goal, cfg.reward().r_arrival());
      }
      if (status == AgentStatus::kCollided) {
        EXPECT_EQ(out[i].reward.collision, cfg.reward().r_collision());
      }
      EXPECT_EQ(out[i].obs.scan.size(), cfg.laser().beams());
    }
    EXPECT_LE(env.Window(0).size(), cfg.map().frames());
  }
  for (int e : endings) EXPECT_EQ(e, 1);  // every agent ends exactly once
  EXPECT_LE(steps, static_cast<std::size_t>(cfg.sim().time_limit_s() / cfg.sim().step_s()) + 1);
  const std::vector<EpisodeMetrics> results = env.EpisodeResults();
  ASSERT_EQ(results.size(), env.num_agents());
  for (const EpisodeMetrics& m : results) {
    EXPECT_EQ(m.scenario, "random");
    EXPECT_EQ(int(m.success) + int(m.collision) + int(m.timeout), 1);
  }
}

// Fraction of the newest frame's set pixels that the oldest frame also marks within ±1 px.
double NewestMatchedByOldest(const std::vector<uint8_t>& stack, const std::vector<int64_t>& shape) {
  const int64_t frames = shape[0], rows = shape[1], cols = shape[2];
  const uint8_t* newest = stack.data() + (frames - 1) * rows * cols;
  const uint8_t* oldest = stack.data();
  int64_t set = 0, matched = 0;
  for (int64_t r = 1; r + 1 < rows; ++r) {
    for (int64_t c = 1; c + 1 < cols; ++c) {
      if (!newest[r * cols + c]) continue;
      ++set;
      bool found = false;
      for (int dr = -1; dr <= 1 && !found; ++dr) {
        for (int dc = -1; dc <= 1 && !found; ++dc) found = oldest[(r + dr) * cols + c + dc];
      }
      matched += found;
    }
  }
  return set == 0 ? 0.0 : static_cast<double>(matched) / set;
}

TEST(CrowdEnv, RealWorldStaticSceneStaysPutOnlyWhenDisentangled) {
  config::Config cfg = Smoke();
  cfg.mutable_sim()->set_num_agents(1);
  CrowdEnv env(cfg, 5);
  env.Reset(config::RANDOM);
  // Drive forward while turning for the ten frames of the stack, with the real laser and world.
  const std::vector<Velocity> commands{{1.0, 1.5}};
  for (int k = 0; k < 12 && !env.done(); ++k) env.Step(commands);
  ASSERT_FALSE(env.done());
  const ObstacleMapEncoder encoder(cfg.map(), cfg.laser());
  const std::vector<int64_t> shape = encoder.shape();
  std::vector<uint8_t> stack(shape[0] * shape[1] * shape[2]);
  const ScanWindow window = env.Window(0);
  encoder.EncodeBinary(window, stack.data());
  const double disentangled = NewestMatchedByOldest(stack, shape);
  // The same scans drawn as if the robot had not moved: the ego-motion-entangled stack.
  std::vector<ScanFrame> frozen;
  for (const ScanFrame* f : window) frozen.push_back({f->ranges, window.back()->odom});
  ScanWindow frozen_window;
  for (const ScanFrame& f : frozen) frozen_window.push_back(&f);
  encoder.EncodeBinary(frozen_window, stack.data());
  const double entangled = NewestMatchedByOldest(stack, shape);
  EXPECT_GT(disentangled, 0.9);
  EXPECT_LT(entangled, disentangled - 0.2);
}

}  // namespace
}  // namespace socnav::sim
