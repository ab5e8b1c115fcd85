#include "modelserver/dataset.h"

#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "sim/state_normalization.h"

namespace socnav::modelserver {
namespace {

const config::MapConfig& ObstacleMapOnly(const config::Config& cfg) {
  if (cfg.encoder().kind() != config::OBSTACLE_MAP) {
    throw std::invalid_argument(
        "modelserver: the world model needs encoder.kind OBSTACLE_MAP, the config has " +
        config::EncoderKind_Name(cfg.encoder().kind()));
  }
  return cfg.map();
}

}  // namespace

GatheredSamples SplitGathered(std::vector<replay::TransitionSample> samples,
                              std::size_t dataset_size) {
  GatheredSamples out;
  const std::size_t n_train = std::min(samples.size(), dataset_size);
  std::set<uint64_t> trained;
  for (std::size_t i = 0; i < n_train; ++i) trained.insert(samples[i].key);
  for (std::size_t i = n_train; i < samples.size(); ++i) {
    if (trained.count(samples[i].key) == 0) out.fresh.push_back(std::move(samples[i]));
  }
  samples.resize(n_train);
  out.train = std::move(samples);
  return out;
}

DatasetBuilder::DatasetBuilder(const config::Config& cfg)
    : laser_(cfg.laser()),
      encoder_(ObstacleMapOnly(cfg), cfg.laser()),
      limits_(sim::LimitsFromConfig(cfg.sim())),
      frames_(cfg.map().frames()),
      rows_(cfg.map().rows()),
      cols_(cfg.map().cols()) {}

TransitionDataset DatasetBuilder::Build(
    const std::vector<replay::TransitionSample>& samples) const {
  const auto n = static_cast<int64_t>(samples.size());
  const int64_t frame = rows_ * cols_;
  TransitionDataset d;
  d.stack = torch::empty({n, frames_, rows_, cols_}, torch::kUInt8);
  d.velocity = torch::empty({n, 2});
  d.goal = torch::empty({n, 2});
  d.action = torch::empty({n, 2});
  d.reward = torch::empty({n});
  d.next_map = torch::empty({n, rows_, cols_}, torch::kUInt8);
  std::vector<uint8_t> next(static_cast<std::size_t>(frames_ * frame));
  float* velocity = d.velocity.data_ptr<float>();
  float* goal = d.goal.data_ptr<float>();
  float* action = d.action.data_ptr<float>();
  float* reward = d.reward.data_ptr<float>();
  for (int64_t i = 0; i < n; ++i) {
    const replay::TransitionSample& s = samples[i];
    replay::RebuildStacks(s, encoder_, laser_, d.stack[i].data_ptr<uint8_t>(), next.data());
    std::copy(next.end() - frame, next.end(), d.next_map[i].data_ptr<uint8_t>());
    const auto v = sim::NormalizeVelocity({s.obs_velocity[0], s.obs_velocity[1]}, limits_);
    const auto g = sim::NormalizeGoal({s.obs_goal[0], s.obs_goal[1]});
    std::copy(v.begin(), v.end(), velocity + 2 * i);
    std::copy(g.begin(), g.end(), goal + 2 * i);
    std::copy(s.action.begin(), s.action.end(), action + 2 * i);
    reward[i] = s.reward;
  }
  return d;
}

StartStates DatasetBuilder::Starts(const std::vector<replay::TransitionSample>& samples) const {
  const TransitionDataset d = Build(samples);
  return {d.stack, d.velocity, d.goal};
}

}  // namespace socnav::modelserver
