#pragma once
// An episode driver over CrowdWorld: draws scenarios from the configured mix, steps the agents,
// and gives each agent its raw observation, reward terms, flags, scan history and metrics.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "sim/crowd_world.h"
#include "sim/encoders.h"
#include "sim/metrics.h"
#include "sim/reward.h"
#include "sim/scenario.h"

namespace socnav::sim {

// What one agent observes after a step (or after Reset), in its own frame where it matters.
struct AgentObservation {
  Scan scan;
  Pose2 odom;          // pose from odometry (noise-free)
  Velocity velocity;   // current velocity
  Vec2 goal_local;     // goal in the agent's frame (x forward, y left), metres
};

// One agent's outcome of one step.
struct AgentStep {
  AgentObservation obs;  // after the step
  RewardTerms reward;
  bool terminal = false;   // arrived or collided this step (no bootstrap)
  bool truncated = false;  // time limit reached this step (bootstrap)
  bool active = false;     // the agent was running before the step (its step counts)
};

class CrowdEnv {
 public:
  // Seeds scenario draws and laser noise from `seed`; same config + seed → same episodes.
  CrowdEnv(const config::Config& cfg, uint64_t seed);

  // Starts a new episode: a scenario kind from the mix (or `kind` when given), a fresh layout.
  void Reset();
  void Reset(config::ScenarioKind kind);

  // Advances one step; commands[i] is agent i's commanded velocity (ignored once it is done).
  // Returns one AgentStep per agent.
  const std::vector<AgentStep>& Step(const std::vector<Velocity>& commands);

  // Agent i's newest observation (after Reset, the initial one).
  const AgentObservation& observation(std::size_t agent) const { return steps_[agent].obs; }

  // Agent i's scan history, oldest first, at most `frames` long (for the encoders).
  ScanWindow Window(std::size_t agent) const;

  // True when every agent has finished.
  bool done() const { return world_.done(); }

  // Each agent's metrics for the episode so far (call when done() for final results).
  std::vector<EpisodeMetrics> EpisodeResults() const;

  const CrowdWorld& world() const { return world_; }
  std::size_t num_agents() const { return world_.agents().size(); }
  const std::string& scenario() const { return scenario_; }

 private:
  void StartEpisode(const ScenarioGenerator& generator);
  void Observe(std::size_t agent, AgentObservation* obs);

  config::Config cfg_;
  std::mt19937_64 rng_;
  std::vector<std::unique_ptr<ScenarioGenerator>> generators_;
  CrowdWorld world_;
  std::string scenario_;
  std::size_t history_frames_;
  std::vector<std::deque<ScanFrame>> history_;
  std::vector<AgentStep> steps_;
  std::vector<EpisodeRecorder> recorders_;
};

}  // namespace socnav::sim
