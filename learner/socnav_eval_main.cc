// socnav-eval: evaluates a learner checkpoint without training: R rounds per scenario, every
// policy-sharing agent on the deterministic actor, the learner's evaluation code and seed; writes
// the paper's Table II (table.csv, table.md) and trajectories-<scenario>.png. `--checkpoint best`
// is the run's best.bundle (<run dir>/<learner.checkpoint_dir>/best.bundle).
// Exit codes: 0 done, 1 unusable checkpoint or runtime failure, 2 bad config or arguments.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "common/nn/compute.h"
#include "common/process/process_main.h"
#include "learner/checkpoint_eval.h"
#include "learner/learner.h"

int main(int argc, char** argv) {
  namespace learner = socnav::learner;
  namespace process = socnav::common::process;
  const std::string name = "socnav-eval";

  CLI::App app{"socnav eval: Table II and trajectory pictures of a learner checkpoint"};
  process::CommonOptions common;
  learner::CheckpointEvalOptions options;
  uint64_t seed = 0;
  app.add_option("--config", common.config_path, "config file (protobuf text format)")->required();
  app.add_option("--checkpoint", options.checkpoint,
                 "learner checkpoint (ckpt-*.bundle), or best: the run's best.bundle")
      ->required();
  app.add_option("--run-dir", common.run_dir,
                 "run directory of --checkpoint best (default: <run.output_dir>/<run.name>)");
  app.add_option("--rounds", options.rounds, "episodes per scenario (default 20)")
      ->check(CLI::Range(1u, 100000u));
  CLI::Option* seed_option =
      app.add_option("--seed", seed, "evaluation seed (default: the learner's, from run.seed)");
  app.add_option("--out", options.out_dir,
                 "output folder (default: the checkpoint path without .bundle, plus -eval)");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;
  if (seed_option->count() > 0) options.seed = seed;

  torch::Device device(torch::kCPU);
  const std::optional<socnav::config::Config> cfg =
      process::LoadProcessConfig(name, &common, [&](const socnav::config::Config& c) {
        device = socnav::common::nn::ApplyComputeConfig(c.compute());
      });
  if (!cfg) return process::kExitBadConfig;
  options.checkpoint = learner::ResolveCheckpoint(*cfg, common.run_dir, options.checkpoint);
  if (options.out_dir.empty()) {
    std::filesystem::path out(options.checkpoint);
    out.replace_extension();
    options.out_dir = out.string() + "-eval";
  }

  return process::RunReportingFailure(name, [&] {
    const learner::CheckpointEvalReport report = learner::EvaluateCheckpoint(*cfg, options, device);
    const learner::EvalScore score = learner::ScoreOf(learner::CurvePoints(report.result));
    const std::string se = score.success_se
                               ? fmt::format(" (standard error {:.1f})", *score.success_se)
                               : std::string(" (one round: no standard error)");
    std::printf(
        "%s (%llu updates, %llu env steps)\n\n%s\nmean over scenarios: %.1f %% success%s, %.1f "
        "%% collisions, %.1f %% time-outs\nwrote %zu files under %s\n",
        options.checkpoint.c_str(), static_cast<unsigned long long>(report.result.updates),
        static_cast<unsigned long long>(report.result.env_steps), report.tables.markdown.c_str(),
        score.success_rate, se.c_str(), score.collision_rate, score.timeout_rate,
        report.files.size(), options.out_dir.c_str());
    return process::kExitOk;
  });
}
