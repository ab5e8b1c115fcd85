#pragma once
// What one evaluation of a policy writes: the paper's Table II (FormatEvalTables; the learner's
// eval-<updates>.csv and .md under <run-dir>/eval, socnav-eval's table.csv and .md), one
// curve.csv row per scenario per evaluation, learning_curve.png (the success rate's mean over
// scenarios with its standard error, per scenario, and mean return against env steps, the
// paper's Fig. 6), redrawn from curve.csv each time so a resumed run keeps its history, and
// trajectory pictures (the paper's Fig. 7). EvalScore and Beats: how one evaluation ranks
// against another (the learner's best checkpoint).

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
  std::vector<uint32_t> rounds;              // the round of its scenario that episodes[i] ran in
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
  // Standard error of success_rate (points), each episode's agents taken as one cluster (they
  // share a world); unset with fewer than two rounds and in rows written before the column.
  std::optional<double> success_se;
};

// One evaluation as a whole: its curve rows' means over scenarios.
struct EvalScore {
  uint64_t updates = 0;
  std::optional<uint64_t> env_steps;
  double success_rate = 0.0;  // %
  double collision_rate = 0.0;
  double timeout_rate = 0.0;
  double mean_return = 0.0;
  // Standard error of success_rate: sqrt(sum of the scenarios' squared errors) / scenarios;
  // unset when a scenario has none.
  std::optional<double> success_se;
};

// The means over the scenarios of `points`, the rows of one evaluation (at points[0].updates);
// throws std::invalid_argument when `points` is empty or mixes update counts.
EvalScore ScoreOf(const std::vector<CurvePoint>& points);

// The evaluations of a curve in update order, one EvalScore per update count.
std::vector<EvalScore> ScoresOf(const std::vector<CurvePoint>& curve);

// Whether `candidate` ranks above `incumbent`: higher mean success; at equal success (within
// 1e-9) lower mean collision rate; then higher mean return. A full tie keeps the incumbent.
bool Beats(const EvalScore& candidate, const EvalScore& incumbent);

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
// redraws learning_curve.png in `eval_dir` (created if missing), marking the evaluation at
// `best_updates` when given; returns the paths written. Throws std::runtime_error naming the
// file that cannot be written or read back.
std::vector<std::string> WriteEvalReport(const std::string& eval_dir, const EvalResult& result,
                                         const config::MetricsConfig& metrics,
                                         std::optional<uint64_t> best_updates = std::nullopt);

// The rows of a curve.csv; rows of older layouts, without env_steps (7 fields) or without
// success_se (8 fields), are read with those unset, so a run resumed across the change keeps its
// history. Throws std::runtime_error naming the file and line of a bad row.
std::vector<CurvePoint> ReadCurve(const std::string& path);

// Success rate (left: the mean over scenarios with a band of its standard error, and each
// scenario) and mean return per scenario (right) against env steps, as a PNG at `path`, each
// evaluation's update count written at its point; against updates when a row has no env steps.
// With `best_updates`, the evaluation at that update count is marked "best". Throws
// std::runtime_error when it cannot be written.
void DrawLearningCurve(const std::vector<CurvePoint>& points, const std::string& path,
                       std::optional<uint64_t> best_updates = std::nullopt);

}  // namespace socnav::learner
