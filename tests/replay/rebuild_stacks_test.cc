// RebuildStacks against the encoder applied to the original scans at mm resolution, on real
// episodes recorded from sim::CrowdEnv with the smoke preset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "common/config_loader.h"
#include "replay/env_table.h"
#include "replay/sample.h"
#include "sim/crowd_env.h"
#include "sim/scan_codec.h"
#include "sim/scripted_policy.h"
#include "tests/support/step_records.h"

namespace socnav::replay {
namespace {

// One recorded agent-step: the record as an actor sends it, and the original float scan.
struct Recorded {
  common::StepRecord record;
  sim::Scan scan;
};

// The record actor 4 sends from world 2 for agent `agent`'s observation `obs`.
common::StepRecord ToRecord(const sim::AgentObservation& obs, const config::Config& cfg,
                            uint32_t agent, uint64_t episode, uint32_t step) {
  return test_support::StepRecordOf(obs, cfg, 4, 2, agent, episode, step);
}

// Every agent's records of `episodes` goal-seeking episodes, per agent-episode in step order.
std::vector<std::vector<Recorded>> RecordEpisodes(const config::Config& cfg, int episodes) {
  sim::CrowdEnv env(cfg, 5);
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  std::vector<std::vector<Recorded>> out;
  for (int e = 0; e < episodes; ++e) {
    env.Reset();
    const std::size_t first = out.size();
    for (std::size_t i = 0; i < env.num_agents(); ++i) {
      out.push_back({{ToRecord(env.observation(i), cfg, i, e, 0), env.observation(i).scan}});
    }
    std::vector<sim::Velocity> commands(env.num_agents());
    while (!env.done()) {
      for (std::size_t i = 0; i < env.num_agents(); ++i) {
        commands[i] = sim::GoalSeekingCommand(env.observation(i), cfg.laser(), limits);
      }
      const std::vector<sim::AgentStep>& steps = env.Step(commands);
      for (std::size_t i = 0; i < steps.size(); ++i) {
        if (!steps[i].active) continue;
        std::vector<Recorded>& agent = out[first + i];
        Recorded rec{ToRecord(steps[i].obs, cfg, i, e, agent.size()), steps[i].obs.scan};
        rec.record.action = {static_cast<float>(2.0 * commands[i].v / cfg.sim().max_v() - 1.0),
                             static_cast<float>(commands[i].w / cfg.sim().max_w())};
        rec.record.reward = static_cast<float>(steps[i].reward.total());
        rec.record.terminal = steps[i].terminal;
        rec.record.truncated = steps[i].truncated;
        rec.record.policy_version = 3;
        agent.push_back(rec);
      }
    }
  }
  return out;
}

// The original scan at mm resolution, computed here independently of scan_codec.
sim::ScanFrame QuantizedFrame(const Recorded& r, double range_max) {
  sim::ScanFrame f;
  const auto no_return = static_cast<float>(range_max);
  for (const float v : r.scan) {
    const double mm = std::round(v * 1000.0);
    f.ranges.push_back(
        v >= no_return || mm >= range_max * 1000.0 ? no_return : static_cast<float>(mm) / 1000.0f);
  }
  f.odom = {r.record.pose[0], r.record.pose[1], r.record.pose[2]};
  return f;
}

// The encoder's stack over records max(0, newest - F + 1) .. newest of one agent-episode.
std::vector<uint8_t> ReferenceStack(const std::vector<Recorded>& episode, std::size_t newest,
                                    const sim::ObstacleMapEncoder& encoder, double range_max,
                                    std::size_t stack_bytes) {
  const std::size_t frames = encoder.frames();
  const std::size_t first = newest + 1 > frames ? newest + 1 - frames : 0;
  std::vector<sim::ScanFrame> scans;
  for (std::size_t i = first; i <= newest; ++i)
    scans.push_back(QuantizedFrame(episode[i], range_max));
  sim::ScanWindow window;
  for (const sim::ScanFrame& f : scans) window.push_back(&f);
  std::vector<uint8_t> stack(stack_bytes);
  encoder.EncodeBinary(window, stack.data());
  return stack;
}

TEST(ReplayRebuildStacks, MatchesTheEncoderOnMmQuantizedScans) {
  const config::Config cfg =
      common::LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/smoke.textproto");
  const double range_max = cfg.laser().range_max_m();
  const std::vector<std::vector<Recorded>> episodes = RecordEpisodes(cfg, 2);
  const sim::ObstacleMapEncoder encoder(cfg.map(), cfg.laser());
  const std::size_t stack_bytes =
      static_cast<std::size_t>(cfg.map().frames()) * cfg.map().rows() * cfg.map().cols();

  TableOptions options;
  options.name = "env";
  EnvTable table(options, cfg.laser().beams(), cfg.map().frames());
  std::size_t transitions = 0;
  for (const std::vector<Recorded>& episode : episodes) {
    std::vector<common::StepRecord> records;
    for (const Recorded& r : episode) records.push_back(r.record);
    transitions += table.Insert(records, 0);
  }
  ASSERT_EQ(table.size(), transitions);
  ASSERT_GT(transitions, 2u * cfg.map().frames()) << "episodes too short to cover a full stack";

  std::vector<uint8_t> obs(stack_bytes);
  std::vector<uint8_t> next(stack_bytes);
  std::size_t set_pixels = 0;
  std::mt19937_64 rng(9);
  std::vector<uint64_t> keys(transitions);
  for (uint64_t key = 0; key < transitions; ++key) keys[key] = key;
  for (const uint64_t key : table.SampleKeys(64, rng)) keys.push_back(key);
  for (const uint64_t key : keys) {
    const TransitionSample s = table.Get(key);
    const std::vector<Recorded>& episode = episodes[s.episode * cfg.sim().num_agents() + s.agent];
    RebuildStacks(s, encoder, cfg.laser(), obs.data(), next.data());
    const std::vector<uint8_t> want_obs =
        ReferenceStack(episode, s.step - 1, encoder, range_max, stack_bytes);
    const std::vector<uint8_t> want_next =
        ReferenceStack(episode, s.step, encoder, range_max, stack_bytes);
    ASSERT_EQ(std::memcmp(obs.data(), want_obs.data(), stack_bytes), 0) << "obs, step " << s.step;
    ASSERT_EQ(std::memcmp(next.data(), want_next.data(), stack_bytes), 0)
        << "next, step " << s.step;
    const common::StepRecord& r = episode[s.step].record;
    EXPECT_EQ(s.action, r.action);
    EXPECT_EQ(s.reward, r.reward);
    EXPECT_EQ(s.terminal, r.terminal);
    EXPECT_EQ(s.truncated, r.truncated);
    EXPECT_EQ(s.obs_velocity, episode[s.step - 1].record.velocity);
    EXPECT_EQ(s.next_goal, r.goal_local);
    for (const uint8_t v : next) set_pixels += v;
  }
  EXPECT_GT(set_pixels, 0u) << "the maps saw no obstacle at all";
}

}  // namespace
}  // namespace socnav::replay
