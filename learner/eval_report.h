#pragma once
// What one evaluation of a policy writes: the paper's Table II (FormatEvalTables; the learner's
// eval-<updates>.csv and .md under <run-dir>/eval, socnav-eval's table.csv and .md), one
// curve.csv row per scenario per evaluation, learning_curve.png (success rate per scenario and
// mean return against env steps, the paper's Fig. 6), redrawn from curve.csv each time so a
// resumed run keeps its history, and trajectory pictures (the paper's Fig. 7).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "sim/agent_state.h"
#include "sim/metrics.h"
#include "sim/scenario.h"

namespace socnav::learner {

// Every agent's path over one evaluation episode, on its layout.
struct EvalTrajectory {
  std::string scenario;
  sim::ScenarioLayout layout;
  std::vector<std::vector<sim::Pose2>> paths;  // per agent, start pose first
};

// The episodes of one evaluation: one per agent per episode.
struct EvalResult {
  uint64_t updates = 0;    // learner updates of the policy evaluated
  uint64_t env_steps = 0;  // replay env inserts (stored main-agent transitions) it trained on
  uint64_t policy_version = 0;
  std::vector<sim::EpisodeMetrics> episodes;
  std::vector<double> returns;               // undiscounted return of episodes[i]
  std::vector<EvalTrajectory> trajectories;  // the first episode of each scenario
};

// One curve.csv row.
struct CurvePoint {
  uint64_t updates = 0;
  std::optional<uint64_t> env_steps;  // unset in rows of curve.csv files from before the column
  std::string scenario;
  std::size_t episodes = 0;
  double success_rate = 0.0;  // %
  double collision_rate = 0.0;
  double timeout_rate = 0.0;
  double mean_return = 0.0;
};

// The paper's Table II of one evaluation, per scenario.
struct EvalTables {
  std::vector<sim::ScenarioSummary> summary;  // sim::Summarize of the episodes
  std::string csv;                            // sim::FormatCsv of the summary
  std::string markdown;                       // sim::FormatMarkdown of the summary
};

// Summarizes `result`'s episodes and formats them (what the learner and socnav-eval write).
EvalTables FormatEvalTables(const EvalResult& result);

// Writes one <dir>/<prefix><scenario>.png per result.trajectories entry (every agent's path,
// start and goal); returns the paths. Throws std::runtime_error when one cannot be written.
std::vector<std::string> WriteTrajectoryPngs(const std::string& dir, const std::string& prefix,
                                             const EvalResult& result);

// The curve rows of `result`, one per scenario in name order.
std::vector<CurvePoint> CurvePoints(const EvalResult& result);

// Writes eval-<updates>.csv and .md, appends to curve.csv (with its header when new) and
// redraws learning_curve.png in `eval_dir` (created if missing); returns the paths written.
// Throws std::runtime_error naming the file that cannot be written or read back.
std::vector<std::string> WriteEvalReport(const std::string& eval_dir, const EvalResult& result,
                                         const config::MetricsConfig& metrics);

// The rows of a curve.csv; rows of the older layout without env_steps (7 fields) are read with
// env_steps unset, so a run resumed across the change keeps its history. Throws
// std::runtime_error naming the file and line of a bad row.
std::vector<CurvePoint> ReadCurve(const std::string& path);

// Success rate per scenario (left) and mean return per scenario (right) against env steps, as a
// PNG at `path`, each evaluation's update count written at its point; against updates when a
// row has no env steps. Throws std::runtime_error when it cannot be written.
void DrawLearningCurve(const std::vector<CurvePoint>& points, const std::string& path);

}  // namespace socnav::learner
