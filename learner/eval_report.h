#pragma once
// What one evaluation of the learner's policy writes under <run-dir>/eval: the metrics table
// of the sim library per evaluation (eval-<updates>.csv and .md), one curve.csv row per scenario
// per evaluation, and learning_curve.png (success rate per scenario and mean return against
// updates), redrawn from curve.csv each time so a resumed run keeps its history.

#include <cstdint>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "sim/metrics.h"

namespace socnav::learner {

// The episodes of one evaluation: one per agent per episode.
struct EvalResult {
  uint64_t updates = 0;  // learner updates of the policy evaluated
  uint64_t policy_version = 0;
  std::vector<sim::EpisodeMetrics> episodes;
  std::vector<double> returns;  // undiscounted return of episodes[i]
};

// One curve.csv row.
struct CurvePoint {
  uint64_t updates = 0;
  std::string scenario;
  std::size_t episodes = 0;
  double success_rate = 0.0;  // %
  double collision_rate = 0.0;
  double timeout_rate = 0.0;
  double mean_return = 0.0;
};

// The curve rows of `result`, one per scenario in name order.
std::vector<CurvePoint> CurvePoints(const EvalResult& result);

// Writes eval-<updates>.csv and .md, appends to curve.csv (with its header when new) and
// redraws learning_curve.png in `eval_dir` (created if missing); returns the paths written.
// Throws std::runtime_error naming the file that cannot be written or read back.
std::vector<std::string> WriteEvalReport(const std::string& eval_dir, const EvalResult& result,
                                         const config::MetricsConfig& metrics);

// The rows of a curve.csv; throws std::runtime_error naming the file and line of a bad row.
std::vector<CurvePoint> ReadCurve(const std::string& path);

// Success rate per scenario (left) and mean return per scenario (right) against updates, as a
// PNG at `path`; throws std::runtime_error when it cannot be written.
void DrawLearningCurve(const std::vector<CurvePoint>& points, const std::string& path);

}  // namespace socnav::learner
