#pragma once
// Evaluating a learner checkpoint without training (the library behind socnav-eval): its actor
// through EvaluatePolicy, the same code and default seed as the learner's periodic evaluations,
// so one checkpoint gives the same numbers in both; the paper's Table II as CSV and Markdown and
// one trajectory picture per scenario (the paper's Fig. 7).

#include <torch/torch.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "learner/eval_report.h"

namespace socnav::learner {

struct CheckpointEvalOptions {
  std::string checkpoint;        // a learner ckpt-*.bundle
  uint32_t rounds = 20;          // episodes per scenario, every policy-sharing agent in each
  std::optional<uint64_t> seed;  // unset: DefaultEvalSeed(cfg), what the learner uses
  std::string out_dir;           // empty: nothing written
};

struct CheckpointEvalReport {
  EvalResult result;  // updates, env steps and policy version from the checkpoint's counters
  EvalTables tables;
  std::vector<std::string> files;  // what was written under out_dir
};

// Loads options.checkpoint's actor for cfg (LoadCheckpointActor: common::weights::BundleError
// naming the file when it cannot be used), evaluates it on `device` and, with out_dir, writes there
// table.csv, table.md and trajectories-<scenario>.png. Throws std::invalid_argument on zero
// rounds, std::runtime_error when out_dir cannot be written.
CheckpointEvalReport EvaluateCheckpoint(const config::Config& cfg,
                                        const CheckpointEvalOptions& options, torch::Device device);

}  // namespace socnav::learner
