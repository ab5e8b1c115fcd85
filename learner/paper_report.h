#pragma once
// The paper harness's report (bench/paper/run_all.sh): from every finished run under one root,
// <root>/<method>/seed-<seed>/ with its config.textproto, the learner's eval/curve.csv and
// socnav-eval's final table.csv, the paper's Table II (mean ± std over seeds beside the paper's
// rows) and Fig. 6 (average reward at fixed env-step marks, mean ± std over seeds, as CSV and
// PNG, and each method's final value).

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
  uint64_t eval_every_env_steps = 0;        // its config's: Fig. 6's marks are its multiples
  std::vector<CurvePoint> curve;            // the learner's periodic evaluations
  std::vector<sim::ScenarioSummary> table;  // socnav-eval of its final checkpoint
};

// What ReadPaperRuns found.
struct PaperRuns {
  std::vector<PaperRun> runs;           // methods in paper order (PaperMethodOrder), then seeds
  std::vector<std::string> unfinished;  // run folders without a final table yet
};

// Reads every <root>/<method>/seed-<n> folder: those with final/table.csv are runs (their
// eval/curve.csv may be missing: no periodic evaluation; config.textproto is read when it is
// there), the others are listed as unfinished. Throws std::runtime_error naming the file of a
// table, curve or config that does not parse, or a root that is not a folder.
PaperRuns ReadPaperRuns(const std::string& root);

// The paper's Table II as markdown: per scenario (passing, towards, crossing, random) success %,
// arriving time, ego and social score, mean ± std over seeds for each method, with the paper's
// FDMCA, MNDS and OURS rows beside ours.
std::string FormatTable2(const std::vector<PaperRun>& runs);

// One point of Fig. 6: a method's seeds at one env-step mark, a multiple of their
// learner.eval_every_env_steps. A seed's value there is its evaluation the mark triggered: the
// first at or past the mark and before the next one (the learner evaluates once the stored env
// steps pass a multiple, a few steps after it). Its other evaluations (the one a stop makes and
// the one after a resume, the final one after the mark at the budget) do not count, so they
// shift nothing.
struct RewardPoint {
  std::string method;
  uint64_t env_steps = 0;        // the mark
  double updates = 0.0;          // mean over the seeds of their evaluations' update counts
  double mean_reward = 0.0;      // mean over seeds of the mean return over scenarios
  double std_reward = 0.0;       // sample standard deviation over seeds (0 for one seed)
  std::size_t seeds = 0;         // seeds evaluated at this mark
  std::size_t method_seeds = 0;  // the method's seeds with evaluations: more than `seeds` when
                                 // some have not reached (or missed) this mark
};

// Fig. 6's points, per method in paper order, then by mark. Throws std::runtime_error naming
// the run whose config sets no learner.eval_every_env_steps, or whose curve.csv has rows without
// env steps (written before the column), when it has evaluations: they have no mark.
std::vector<RewardPoint> AverageRewardCurves(const std::vector<PaperRun>& runs);

// Each method's final Fig. 6 value: its point at the last mark every one of its seeds reached
// (none for a method whose seeds share no mark).
std::vector<RewardPoint> FinalRewards(const std::vector<RewardPoint>& points);

// The final values as markdown: method, env steps, seeds and mean ± std average reward.
std::string FormatFinalRewards(const std::vector<RewardPoint>& finals);

// The points as CSV with a header line.
std::string FormatRewardCsv(const std::vector<RewardPoint>& points);

// Fig. 6 as a PNG at `path`: one line per method with its ± std band, its legend saying how many
// of its points have fewer seeds than it has (fig6.csv says which). Throws std::runtime_error
// when it cannot be written.
void DrawRewardFigure(const std::vector<RewardPoint>& points, const std::string& path);

// Writes table2.md (with Fig. 6's final values), fig6.csv and fig6.png under `out_dir` (created
// if missing) from the runs under `root`; returns the paths written. Throws std::runtime_error as
// ReadPaperRuns does, when no run is finished, or when a file cannot be written.
std::vector<std::string> WritePaperReport(const std::string& root, const std::string& out_dir);

}  // namespace socnav::learner
