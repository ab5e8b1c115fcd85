#include "sim/crowd_env.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "common/config_loader.h"
#include "sim/episode_runner.h"
#include "sim/scripted_policy.h"
#include "tests/support/scratch_dir.h"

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

// The episodes of `socnav-sim -c <sim { num_agents: 3 time_limit_s: 20 } laser { beams: 90 }>
// -s all -n 2 --seed 11 --png-episodes 0` as its episodes.csv prints them.
std::string GoalSeekingEpisodes(const config::Config& cfg) {
  EpisodeRunOptions options;
  options.cfg = cfg;
  options.scenarios = {config::PASSING, config::TOWARDS, config::CROSSING, config::RANDOM};
  options.episodes = 2;
  options.seed = 11;
  options.png_episodes = 0;
  options.out_dir = test_support::ClearedDir("sim", "episodes").string();
  std::string out;
  for (const EpisodeMetrics& m : RunEpisodes(options).episodes) {
    out += fmt::format("{},{},{},{},{:.2f},{:.2f},{:.2f},{:.3f},{:.3f},{:.4f},{}\n", m.scenario,
                       int(m.success), int(m.collision), int(m.timeout), m.time_s, m.ego_score,
                       m.social_score, m.path_length_m, m.min_separation_m, m.jerk, m.steps);
  }
  return out;
}

TEST(CrowdEnv, WithoutPedestriansEpisodesAreThoseOfBeforePedestrians) {
  // What socnav-sim wrote for this config at 4f4a963, before pedestrians joined the world.
  const std::string before =
      "passing,1,0,0,8.50,96.47,94.12,7.550,0.092,1.2651,85\n"
      "passing,1,0,0,8.50,96.47,94.12,7.545,0.092,1.5059,85\n"
      "passing,1,0,0,8.80,92.05,100.00,7.762,0.864,1.4634,88\n"
      "passing,0,1,0,3.00,80.00,100.00,1.880,1.559,2.5000,30\n"
      "passing,1,0,0,10.70,69.16,94.39,7.767,0.577,1.5536,107\n"
      "passing,1,0,0,8.80,88.64,96.59,7.830,0.577,1.4542,88\n"
      "towards,0,1,0,4.60,97.83,0.00,3.620,0.158,2.1591,46\n"
      "towards,0,1,0,4.60,73.91,91.30,3.620,0.158,2.1591,46\n"
      "towards,1,0,0,8.20,100.00,100.00,7.250,0.677,1.3125,82\n"
      "towards,0,1,0,6.00,81.67,93.33,4.710,0.243,1.4857,60\n"
      "towards,0,1,0,4.70,74.47,91.49,3.605,0.105,2.1110,47\n"
      "towards,0,1,0,7.90,91.14,100.00,6.675,0.977,0.7792,79\n"
      "crossing,1,0,0,8.70,94.25,85.06,7.566,0.130,1.4722,87\n"
      "crossing,1,0,0,8.50,98.82,82.35,7.461,0.130,1.5172,85\n"
      "crossing,1,0,0,8.20,100.00,98.78,7.250,0.351,1.3125,82\n"
      "crossing,1,0,0,9.30,90.32,100.00,7.966,0.868,1.4569,93\n"
      "crossing,0,1,0,3.70,86.49,100.00,2.610,0.992,2.1429,37\n"
      "crossing,1,0,0,8.20,97.56,100.00,7.250,0.868,1.3125,82\n"
      "random,1,0,0,8.50,95.29,95.29,7.550,0.094,1.2651,85\n"
      "random,1,0,0,9.60,89.58,69.79,7.542,0.094,1.3298,96\n"
      "random,1,0,0,8.30,80.72,100.00,7.350,3.451,1.2963,83\n"
      "random,0,1,0,3.10,87.10,100.00,2.045,1.217,2.7586,31\n"
      "random,1,0,0,9.80,81.63,100.00,7.743,1.313,1.6618,98\n"
      "random,0,1,0,3.40,55.88,100.00,1.194,8.080,2.2132,34\n";
  config::Config cfg =
      common::ParseConfig("sim { num_agents: 3 time_limit_s: 20 }\nlaser { beams: 90 }\n", "gold");
  EXPECT_EQ(GoalSeekingEpisodes(cfg), before);
  // Pedestrian settings other than the count change nothing either.
  cfg.mutable_sim()->mutable_pedestrians()->set_kind(config::PedestrianConfig::SOCIAL_FORCE);
  cfg.mutable_sim()->mutable_pedestrians()->set_visible(true);
  cfg.mutable_sim()->mutable_pedestrians()->set_radius_max_m(1.0);
  EXPECT_EQ(GoalSeekingEpisodes(cfg), before);
}

// One standing agent and one pedestrian head on along the same line (TOWARDS, no jitter).
config::Config HeadOnWithAPedestrian(bool visible) {
  config::Config cfg;
  cfg.mutable_sim()->set_num_agents(1);
  cfg.mutable_sim()->set_num_obstacles(0);
  cfg.mutable_sim()->set_time_limit_s(15.0);
  cfg.mutable_sim()->mutable_pedestrians()->set_count(1);
  cfg.mutable_sim()->mutable_pedestrians()->set_visible(visible);
  cfg.mutable_scenario()->set_jitter_m(0.0);
  cfg.mutable_laser()->set_beams(60);
  return cfg;
}

// The standing agent's metrics over one TOWARDS episode of `cfg`.
ScenarioSummary StandingAgentSummary(const config::Config& cfg) {
  CrowdEnv env(cfg, 2);
  env.Reset(config::TOWARDS);
  EXPECT_EQ(env.world().pedestrians().size(), 1u);
  while (!env.done()) env.Step({{}});
  const std::vector<ScenarioSummary> rows = Summarize(env.EpisodeResults());
  EXPECT_EQ(rows.size(), 1u);
  return rows.at(0);
}

TEST(CrowdEnv, APedestrianWalkingIntoAStandingAgentIsAPedestrianCollision) {
  const ScenarioSummary hit = StandingAgentSummary(HeadOnWithAPedestrian(false));
  EXPECT_DOUBLE_EQ(hit.collision_rate, 100.0);
  EXPECT_DOUBLE_EQ(hit.pedestrian_collision_rate, 100.0);
  EXPECT_LE(hit.min_separation_m, 0.0);
  EXPECT_LT(hit.social_score, 100.0);

  const ScenarioSummary avoided = StandingAgentSummary(HeadOnWithAPedestrian(true));
  EXPECT_DOUBLE_EQ(avoided.collision_rate, 0.0);
  EXPECT_DOUBLE_EQ(avoided.pedestrian_collision_rate, 0.0);
  EXPECT_DOUBLE_EQ(avoided.timeout_rate, 100.0);
  EXPECT_GT(avoided.min_separation_m, 0.0);
  EXPECT_LT(avoided.min_separation_m, 1.0);  // it came by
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
