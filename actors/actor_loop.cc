#include "actors/actor_loop.h"

#include <zlib.h>

#include <algorithm>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "common/schedule.h"
#include "sim/agent_state.h"
#include "sim/scan_codec.h"
#include "sim/split_mix.h"
#include "sim/state_normalization.h"

namespace socnav::actors {
namespace {

using sim::SplitMix64;

// The stream id of the loop's own generator (noise, warm-up actions), above any world index.
constexpr uint32_t kLoopStream = 0xffffffffu;

}  // namespace

uint64_t DeriveSeed(uint64_t run_seed, uint32_t actor, uint32_t world) {
  return SplitMix64(SplitMix64(SplitMix64(run_seed) ^ actor) ^ world);
}

uint32_t StackDigest(const float* stack, std::size_t size) {
  std::vector<Bytef> bytes(size);
  for (std::size_t i = 0; i < size; ++i) bytes[i] = stack[i] != 0.0f ? 1 : 0;
  uLong crc = crc32_z(0L, Z_NULL, 0);
  if (size > 0) crc = crc32_z(crc, bytes.data(), size);
  return static_cast<uint32_t>(crc);
}

ActorLoop::ActorLoop(const config::Config& cfg, const ActorOptions& options,
                     std::shared_ptr<Policy> policy, ActorSink* sink)
    : cfg_(cfg),
      options_(options),
      sink_(sink),
      limits_(sim::LimitsFromConfig(cfg.sim())),
      encoder_(sim::MakeEncoder(cfg)),
      rng_(DeriveSeed(cfg.run().seed(), options.actor_id, kLoopStream)),
      policy_(std::move(policy)) {
  if (options.worlds == 0) throw std::invalid_argument("ActorLoop: worlds must be at least 1");
  if (options.batch_steps == 0) {
    throw std::invalid_argument("ActorLoop: batch_steps must be at least 1");
  }
  if (!policy_) throw std::invalid_argument("ActorLoop: a policy is required");
  if (sink_ == nullptr) throw std::invalid_argument("ActorLoop: a sink is required");
  policy_version_ = policy_->version();
  batch_.laser_shape = encoder_->shape();
  worlds_.resize(options.worlds);
  for (uint32_t w = 0; w < options.worlds; ++w) {
    worlds_[w].env =
        std::make_unique<sim::CrowdEnv>(cfg, DeriveSeed(cfg.run().seed(), options.actor_id, w));
    worlds_[w].episode = options.episode_id_base;
    StartEpisode(w);
  }
}

void ActorLoop::StartEpisode(uint32_t w) {
  World& world = worlds_[w];
  world.env->Reset();
  const std::size_t n = world.env->num_agents();
  world.step.assign(n, 0);
  world.returns.assign(n, 0.0);
  for (uint32_t i = 0; i < n; ++i) {
    if (Recorded(i)) pending_.push_back(MakeRecord(w, i));
  }
}

common::StepRecord ActorLoop::MakeRecord(uint32_t w, uint32_t agent) const {
  const World& world = worlds_[w];
  const sim::AgentObservation& obs = world.env->observation(agent);
  common::StepRecord r;
  r.actor = options_.actor_id;
  r.world = w;
  r.agent = agent;
  r.episode = world.episode;
  r.step = world.step[agent];
  r.scan_mm = sim::ScanToMm(obs.scan, cfg_.laser().range_max_m());
  r.pose = sim::PoseToWire(obs.odom);
  r.velocity = {static_cast<float>(obs.velocity.v), static_cast<float>(obs.velocity.w)};
  r.goal_local = {static_cast<float>(obs.goal_local.x), static_cast<float>(obs.goal_local.y)};
  return r;
}

std::shared_ptr<Policy> ActorLoop::CurrentPolicy() const {
  common::MutexLock lock(policy_mu_);
  return policy_;
}

void ActorLoop::SwapPolicy(std::shared_ptr<Policy> policy) {
  if (!policy) throw std::invalid_argument("ActorLoop::SwapPolicy: null policy");
  const uint64_t version = policy->version();
  {
    common::MutexLock lock(policy_mu_);
    policy_ = std::move(policy);
  }
  policy_version_ = version;
}

void ActorLoop::EncodeStates(const std::vector<std::pair<uint32_t, uint32_t>>& running) {
  const std::size_t laser_size =
      std::accumulate(batch_.laser_shape.begin(), batch_.laser_shape.end(), std::size_t{1},
                      std::multiplies<std::size_t>());
  batch_.size = running.size();
  batch_.laser.resize(running.size() * laser_size);
  batch_.velocity.resize(running.size() * 2);
  batch_.goal.resize(running.size() * 2);
  for (std::size_t j = 0; j < running.size(); ++j) {
    const auto [w, i] = running[j];
    const World& world = worlds_[w];
    const sim::CrowdEnv& env = *world.env;
    const sim::ScanWindow window = env.Window(i);
    const double range_max_m = cfg_.laser().range_max_m();
    wire_frames_.resize(window.size());
    sim::ScanWindow wire_window(window.size());
    for (std::size_t k = 0; k < window.size(); ++k) {
      const sim::Pose2& odom = window[k]->odom;
      const std::vector<uint16_t> mm = sim::ScanToMm(window[k]->ranges, range_max_m);
      sim::MmToScan(mm.data(), mm.size(), range_max_m, &wire_frames_[k].ranges);
      // What the replay rebuilds from (see sim::PoseFromWire on why not an inline round trip).
      wire_frames_[k].odom = sim::PoseFromWire(sim::PoseToWire(odom));
      wire_window[k] = &wire_frames_[k];
    }
    float* stack = batch_.laser.data() + j * laser_size;
    encoder_->Encode(wire_window, stack);
    const auto vel = sim::NormalizeVelocity(env.observation(i).velocity, limits_);
    const auto goal = sim::NormalizeGoal(env.observation(i).goal_local);
    std::copy(vel.begin(), vel.end(), batch_.velocity.begin() + 2 * j);
    std::copy(goal.begin(), goal.end(), batch_.goal.begin() + 2 * j);
    if (options_.stack_observer != nullptr && Recorded(i)) {
      options_.stack_observer->OnStack({options_.actor_id, w, i, world.episode, world.step[i]},
                                       stack, laser_size);
    }
  }
}

void ActorLoop::Step() {
  const std::shared_ptr<Policy> policy = CurrentPolicy();
  const uint64_t version = policy->version();
  const uint64_t env_steps = env_steps_.load();
  const bool warmup = env_steps < options_.warmup_steps;

  // Running agents of every world, in world then agent order.
  std::vector<std::pair<uint32_t, uint32_t>> running;
  for (uint32_t w = 0; w < worlds_.size(); ++w) {
    const auto& agents = worlds_[w].env->world().agents();
    for (uint32_t i = 0; i < agents.size(); ++i) {
      if (agents[i].status == sim::AgentStatus::kRunning) running.emplace_back(w, i);
    }
  }

  if (!warmup || options_.stack_observer != nullptr) EncodeStates(running);
  std::vector<Action> actions;
  if (warmup) {
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    actions.resize(running.size());
    for (Action& a : actions) a = {unit(rng_), unit(rng_)};
  } else {
    actions = policy->Act(batch_);
    if (actions.size() != running.size()) {
      throw std::runtime_error("ActorLoop: the policy returned a wrong number of actions");
    }
    const double noise_std = common::ExplorationNoiseStd(cfg_.td3(), env_steps);
    if (noise_std > 0) {
      std::normal_distribution<float> noise(0.0f, static_cast<float>(noise_std));
      for (Action& a : actions) {
        for (float& x : a) x += noise(rng_);
      }
    }
    for (Action& a : actions) {
      for (float& x : a) x = std::clamp(x, -1.0f, 1.0f);
    }
  }

  // Commands per world; agents that are done get zero (the world ignores them).
  std::vector<std::vector<sim::Velocity>> commands(worlds_.size());
  for (uint32_t w = 0; w < worlds_.size(); ++w) {
    commands[w].assign(worlds_[w].env->num_agents(), sim::Velocity{});
  }
  std::vector<std::vector<Action>> taken(worlds_.size());
  for (uint32_t w = 0; w < worlds_.size(); ++w) taken[w].resize(commands[w].size());
  for (std::size_t j = 0; j < running.size(); ++j) {
    const auto [w, i] = running[j];
    commands[w][i] = sim::ActionToCommand(actions[j][0], actions[j][1], limits_);
    taken[w][i] = actions[j];
  }

  for (uint32_t w = 0; w < worlds_.size(); ++w) {
    World& world = worlds_[w];
    const std::vector<sim::AgentStep>& steps = world.env->Step(commands[w]);
    for (uint32_t i = 0; i < steps.size(); ++i) {
      if (!steps[i].active) continue;
      ++agent_steps_;
      world.returns[i] += steps[i].reward.total();
      ++world.step[i];
      if (!Recorded(i)) continue;
      common::StepRecord r = MakeRecord(w, i);
      r.action = taken[w][i];
      r.reward = static_cast<float>(steps[i].reward.total());
      r.terminal = steps[i].terminal;
      r.truncated = steps[i].truncated;
      r.policy_version = version;
      pending_.push_back(std::move(r));
    }
    ++env_steps_;
    if (world.env->done()) {
      const std::vector<sim::EpisodeMetrics> results = world.env->EpisodeResults();
      for (uint32_t i = 0; i < results.size(); ++i) {
        if (!Recorded(i)) continue;
        sink_->OnEpisode(
            {options_.actor_id, w, i, world.episode, results[i], world.returns[i], version});
      }
      ++episodes_;
      ++world.episode;
      StartEpisode(w);
    }
  }

  ++loop_steps_;
  if (++steps_in_batch_ >= options_.batch_steps) Flush();
}

void ActorLoop::Flush() {
  steps_in_batch_ = 0;
  if (pending_.empty()) return;
  std::vector<common::StepRecord> batch;
  batch.swap(pending_);
  records_ += batch.size();
  transitions_ += std::count_if(batch.begin(), batch.end(),
                                [](const common::StepRecord& r) { return r.step >= 1; });
  sink_->OnBatch(std::move(batch));
}

ActorCounters ActorLoop::counters() const {
  ActorCounters c;
  c.loop_steps = loop_steps_.load();
  c.env_steps = env_steps_.load();
  c.agent_steps = agent_steps_.load();
  c.episodes = episodes_.load();
  c.policy_version = policy_version_.load();
  c.records = records_.load();
  c.transitions = transitions_.load();
  return c;
}

}  // namespace socnav::actors
