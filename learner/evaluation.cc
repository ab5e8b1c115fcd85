#include "learner/evaluation.h"

#include <algorithm>
#include <functional>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <utility>
#include <vector>

#include "sim/crowd_env.h"
#include "sim/encoders.h"
#include "sim/kinematics.h"
#include "sim/split_mix.h"
#include "sim/state_normalization.h"

namespace socnav::learner {

using sim::SplitMix64;

uint64_t DefaultEvalSeed(const config::Config& cfg) { return cfg.run().seed() ^ 0x6576616c5eedULL; }

uint64_t EpisodeSeed(uint64_t seed, config::ScenarioKind kind, uint32_t round) {
  return SplitMix64(SplitMix64(SplitMix64(seed) ^ static_cast<uint64_t>(kind)) ^ round);
}

EvalResult EvaluatePolicy(const config::Config& cfg, common::nn::ActorNet& actor,
                          torch::Device device, uint32_t rounds, uint64_t seed) {
  if (rounds == 0) throw std::invalid_argument("EvaluatePolicy: rounds must be at least 1");
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  const std::unique_ptr<sim::ObservationEncoder> encoder = sim::MakeEncoder(cfg);
  std::vector<int64_t> shape = encoder->shape();
  const auto laser_size = static_cast<std::size_t>(
      std::accumulate(shape.begin(), shape.end(), int64_t{1}, std::multiplies<int64_t>()));
  torch::NoGradGuard no_grad;
  const bool was_training = actor.is_training();
  actor.eval();

  EvalResult result;
  for (const config::ScenarioKind kind :
       {config::PASSING, config::TOWARDS, config::CROSSING, config::RANDOM}) {
    for (uint32_t round = 0; round < rounds; ++round) {
      sim::CrowdEnv env(cfg, EpisodeSeed(seed, kind, round));
      env.Reset(kind);
      const std::size_t n = env.num_agents();
      EvalTrajectory* trajectory = nullptr;
      if (round == 0) {
        result.trajectories.push_back({"", env.world().layout(), {}});
        trajectory = &result.trajectories.back();
        trajectory->paths.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
          trajectory->paths[i].push_back(env.world().agents()[i].pose);
        }
      }
      std::vector<double> returns(n, 0.0);
      std::vector<sim::Velocity> commands(n);
      while (!env.done()) {
        std::vector<std::size_t> running;
        for (std::size_t i = 0; i < n; ++i) {
          if (env.world().agents()[i].status == sim::AgentStatus::kRunning) running.push_back(i);
        }
        const auto b = static_cast<int64_t>(running.size());
        std::vector<int64_t> batch_shape{b};
        batch_shape.insert(batch_shape.end(), shape.begin(), shape.end());
        common::nn::PolicyInput input{torch::empty(batch_shape, torch::kFloat),
                                      torch::empty({b, 2}, torch::kFloat),
                                      torch::empty({b, 2}, torch::kFloat)};
        for (int64_t j = 0; j < b; ++j) {
          const std::size_t i = running[j];
          encoder->Encode(env.Window(i), input.laser.data_ptr<float>() + j * laser_size);
          const auto vel = sim::NormalizeVelocity(env.observation(i).velocity, limits);
          const auto goal = sim::NormalizeGoal(env.observation(i).goal_local);
          std::copy(vel.begin(), vel.end(), input.velocity.data_ptr<float>() + 2 * j);
          std::copy(goal.begin(), goal.end(), input.goal.data_ptr<float>() + 2 * j);
        }
        std::fill(commands.begin(), commands.end(), sim::Velocity{});
        if (b > 0) {
          const torch::Tensor actions =
              actor.forward(input.To(device)).to(torch::kCPU, torch::kFloat).contiguous();
          const float* a = actions.data_ptr<float>();
          for (int64_t j = 0; j < b; ++j) {
            commands[running[j]] = sim::ActionToCommand(a[2 * j], a[2 * j + 1], limits);
          }
        }
        const std::vector<sim::AgentStep>& steps = env.Step(commands);
        for (std::size_t i = 0; i < steps.size(); ++i) {
          if (!steps[i].active) continue;
          returns[i] += steps[i].reward.total();
          if (trajectory != nullptr) trajectory->paths[i].push_back(env.world().agents()[i].pose);
        }
      }
      if (trajectory != nullptr) trajectory->scenario = env.scenario();
      std::vector<sim::EpisodeMetrics> metrics = env.EpisodeResults();
      for (std::size_t i = 0; i < metrics.size(); ++i) {
        result.episodes.push_back(std::move(metrics[i]));
        result.returns.push_back(returns[i]);
        result.rounds.push_back(round);
      }
    }
  }
  actor.train(was_training);
  return result;
}

}  // namespace socnav::learner
