#pragma once
// The paper harness's report (bench/paper/run_all.sh): from every finished run under one root,
// <root>/<method>/seed-<seed>/ with the learner's eval/curve.csv and socnav-eval's final
// table.csv, the paper's Table II (mean ± std over seeds beside the paper's rows) and Fig. 6
// (average reward against env steps, mean ± std over seeds, as CSV and PNG).

#include <cstdint>
#include <string>
#include <vector>

#include "learner/eval_report.h"
#include "sim/metrics.h"

namespace socnav::learner {

// One finished run of one method and seed.
struct PaperRun {
  std::string method;  // deploy/configs/methods/<method>.textproto
  uint64_t seed = 0;
  std::vector<CurvePoint> curve;            // the learner's periodic evaluations
  std::vector<sim::ScenarioSummary> table;  // socnav-eval of its final checkpoint
};

// What ReadPaperRuns found.
struct PaperRuns {
  std::vector<PaperRun> runs;           // methods in paper order (PaperMethodOrder), then seeds
  std::vector<std::string> unfinished;  // run folders without a final table yet
};

// Reads every <root>/<method>/seed-<n> folder: those with final/table.csv are runs (their
// eval/curve.csv may be missing: no periodic evaluation), the others are listed as unfinished.
// Throws std::runtime_error naming the file of a table or curve that does not parse, or a root
// that is not a folder.
PaperRuns ReadPaperRuns(const std::string& root);

// The paper's Table II as markdown: per scenario (passing, towards, crossing, random) success %,
// arriving time, ego and social score, mean ± std over seeds for each method, with the paper's
// FDMCA, MNDS and OURS rows beside ours.
std::string FormatTable2(const std::vector<PaperRun>& runs);

// One point of Fig. 6: the k-th periodic evaluation of each seed of a method (the learners
// evaluate at the same stored env steps, learner.eval_every_env_steps, whatever their speed).
struct RewardPoint {
  std::string method;
  std::size_t evaluation = 0;  // k, from 1
  double updates = 0.0;        // mean over the seeds
  double env_steps = 0.0;      // mean over the seeds
  double mean_reward = 0.0;    // mean over seeds of the mean return over scenarios
  double std_reward = 0.0;     // sample standard deviation over seeds (0 for one seed)
  std::size_t seeds = 0;
};

// Fig. 6's points, per method in paper order, then by evaluation.
std::vector<RewardPoint> AverageRewardCurves(const std::vector<PaperRun>& runs);

// The points as CSV with a header line.
std::string FormatRewardCsv(const std::vector<RewardPoint>& points);

// Fig. 6 as a PNG at `path`: one line per method with its ± std band. Throws
// std::runtime_error when it cannot be written.
void DrawRewardFigure(const std::vector<RewardPoint>& points, const std::string& path);

// Writes table2.md, fig6.csv and fig6.png under `out_dir` (created if missing) from the runs
// under `root`; returns the paths written. Throws std::runtime_error as ReadPaperRuns does, when
// no run is finished, or when a file cannot be written.
std::vector<std::string> WritePaperReport(const std::string& root, const std::string& out_dir);

}  // namespace socnav::learner
