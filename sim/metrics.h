#pragma once
// Evaluation metrics per episode and per scenario (the paper's four plus CrowdNav-style ones).

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "sim/agent_state.h"

namespace socnav::sim {

// What one agent saw and did in one step.
struct StepMetrics {
  Pose2 pose;
  Velocity velocity;
  double min_laser_m = 1e9;        // ego score uses it
  double nearest_dynamic_m = 1e9;  // social score uses it
  double min_separation_m = 1e9;   // to other agents and pedestrians, surface to surface
};

struct EpisodeMetrics {
  std::string scenario;
  bool success = false;  // goal reached without collision within the time limit
  bool collision = false;
  bool pedestrian_collision = false;  // the collision was with a pedestrian
  bool timeout = false;
  double time_s = 0.0;        // episode duration for this agent
  double ego_score = 0.0;     // % of steps with min laser range >= safety distance
  double social_score = 0.0;  // % of steps with no dynamic obstacle within comfort distance
  double path_length_m = 0.0;
  double min_separation_m = 1e9;
  double jerk = 0.0;  // mean |d²v/dt²| over the episode, m/s³
  std::size_t steps = 0;
};

// Accumulates one agent's steps and turns them into EpisodeMetrics.
class EpisodeRecorder {
 public:
  EpisodeRecorder(const config::MetricsConfig& cfg, double step_s, const Pose2& start);
  // Records one step taken by the agent.
  void Add(const StepMetrics& step);
  // The metrics of the episode that ended with `status` (kRunning counts as a timeout);
  // `hit_pedestrian` marks a collision as one with a pedestrian.
  EpisodeMetrics Finish(const std::string& scenario, AgentStatus status,
                        bool hit_pedestrian = false) const;

 private:
  config::MetricsConfig cfg_;
  double step_s_;
  Pose2 last_pose_;
  std::vector<StepMetrics> steps_;
  double path_length_ = 0.0;
};

struct ScenarioSummary {
  std::string scenario;
  std::size_t episodes = 0;
  double success_rate = 0.0;     // %
  double collision_rate = 0.0;   // %
  double timeout_rate = 0.0;     // %
  double arriving_time_s = 0.0;  // mean over successful episodes (NaN when none)
  double ego_score = 0.0;
  double social_score = 0.0;
  double path_length_m = 0.0;     // mean over successful episodes (NaN when none)
  double min_separation_m = 0.0;  // smallest over all episodes
  double jerk = 0.0;
  double pedestrian_collision_rate =
      0.0;  // %, collisions with a pedestrian (in collision_rate too)
};

// Groups episodes by scenario and averages them (scenarios in name order).
std::vector<ScenarioSummary> Summarize(const std::vector<EpisodeMetrics>& episodes);

// A fixed-width results table, with the thresholds used printed above it.
std::string FormatTable(const std::vector<ScenarioSummary>& rows, const config::MetricsConfig& cfg);

// The same rows as a Markdown table in the paper's Table II order (success %, arriving time, ego
// score, social score), then collision %, timeout %, path length, min separation, jerk and
// pedestrian collision %; "-" where there is no value.
std::string FormatMarkdown(const std::vector<ScenarioSummary>& rows);

// The same rows as CSV with a header line.
std::string FormatCsv(const std::vector<ScenarioSummary>& rows);

// The rows of FormatCsv's text (empty fields read as NaN), or of the tables written before the
// pedestrian_collision_rate column (which then reads as NaN). Throws std::runtime_error naming
// `source`, the line and what is wrong for a missing or different header or a bad row.
std::vector<ScenarioSummary> ParseCsv(const std::string& text, const std::string& source);

}  // namespace socnav::sim
