#include "sim/crowd_env.h"

#include <algorithm>
#include <limits>

namespace socnav::sim {

CrowdEnv::CrowdEnv(const config::Config& cfg, uint64_t seed)
    : cfg_(cfg),
      rng_(seed),
      world_(cfg.sim(), cfg.laser()),
      history_frames_(std::max<std::size_t>(cfg.map().frames(), cfg.encoder().raw_frames())) {
  if (cfg.scenario().kinds_size() == 0) {
    generators_.push_back(MakeScenarioGenerator(config::RANDOM, cfg));
  }
  for (int kind : cfg.scenario().kinds()) {
    generators_.push_back(MakeScenarioGenerator(static_cast<config::ScenarioKind>(kind), cfg));
  }
}

void CrowdEnv::Reset() {
  std::uniform_int_distribution<std::size_t> pick(0, generators_.size() - 1);
  StartEpisode(*generators_[pick(rng_)]);
}

void CrowdEnv::Reset(config::ScenarioKind kind) {
  auto it = std::find_if(generators_.begin(), generators_.end(),
                         [&](const auto& g) { return g->name() == ScenarioName(kind); });
  if (it == generators_.end()) {
    generators_.push_back(MakeScenarioGenerator(kind, cfg_));
    it = generators_.end() - 1;
  }
  StartEpisode(**it);
}

void CrowdEnv::StartEpisode(const ScenarioGenerator& generator) {
  const ScenarioLayout layout = generator.Generate(rng_);
  world_.Reset(layout, rng_());
  scenario_ = generator.name();
  const std::size_t n = world_.agents().size();
  history_.assign(n, {});
  steps_.assign(n, {});
  recorders_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    Observe(i, &steps_[i].obs);
    recorders_.emplace_back(cfg_.metrics(), cfg_.sim().step_s(), world_.agents()[i].pose);
  }
}

const std::vector<AgentStep>& CrowdEnv::Step(const std::vector<Velocity>& commands) {
  const std::vector<AgentState>& agents = world_.agents();
  const std::size_t n = agents.size();
  std::vector<double> prev_goal_distance(n);
  std::vector<bool> was_running(n);
  for (std::size_t i = 0; i < n; ++i) {
    prev_goal_distance[i] = Distance({agents[i].pose.x, agents[i].pose.y}, agents[i].goal);
    was_running[i] = agents[i].status == AgentStatus::kRunning;
  }
  world_.Step(commands);
  for (std::size_t i = 0; i < n; ++i) {
    AgentStep& step = steps_[i];
    step.active = was_running[i];
    step.terminal = false;
    step.truncated = false;
    step.reward = {};
    if (!was_running[i]) continue;
    Observe(i, &step.obs);
    const AgentState& agent = agents[i];
    RewardInputs in;
    in.prev_goal_distance = prev_goal_distance[i];
    in.goal_distance = Distance({agent.pose.x, agent.pose.y}, agent.goal);
    in.arrived = agent.status == AgentStatus::kArrived;
    in.collided = agent.status == AgentStatus::kCollided;
    in.min_laser_m = *std::min_element(step.obs.scan.begin(), step.obs.scan.end());
    in.nearest_dynamic_m = world_.NearestDynamicDistance(i);
    step.reward = ComputeReward(cfg_.reward(), in);
    step.terminal = in.arrived || in.collided;
    step.truncated = agent.status == AgentStatus::kTimedOut;
    recorders_[i].Add({agent.pose, agent.velocity, in.min_laser_m, in.nearest_dynamic_m,
                       world_.MinSeparation(i)});
  }
  return steps_;
}

ScanWindow CrowdEnv::Window(std::size_t agent) const {
  ScanWindow window;
  for (const ScanFrame& frame : history_[agent]) window.push_back(&frame);
  return window;
}

std::vector<EpisodeMetrics> CrowdEnv::EpisodeResults() const {
  std::vector<EpisodeMetrics> out;
  for (std::size_t i = 0; i < recorders_.size(); ++i) {
    const AgentState& agent = world_.agents()[i];
    out.push_back(recorders_[i].Finish(scenario_, agent.status, agent.hit_pedestrian));
  }
  return out;
}

void CrowdEnv::Observe(std::size_t agent, AgentObservation* obs) {
  const AgentState& state = world_.agents()[agent];
  world_.Scan(agent, &obs->scan);
  obs->odom = state.pose;
  obs->velocity = state.velocity;
  obs->goal_local = ToLocal(state.pose, state.goal);
  std::deque<ScanFrame>& history = history_[agent];
  history.push_back({obs->scan, obs->odom});
  if (history.size() > history_frames_) history.pop_front();
}

}  // namespace socnav::sim
