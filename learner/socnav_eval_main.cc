// socnav-eval: evaluates a learner checkpoint without training: R rounds per scenario, every
// policy-sharing agent on the deterministic actor, the learner's evaluation code and seed; writes
// the paper's Table II (table.csv, table.md) and trajectories-<scenario>.png.
// Exit codes: 0 done, 1 unusable checkpoint or runtime failure, 2 bad config or arguments.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "common/nn/compute.h"
#include "common/process/process_main.h"
#include "learner/checkpoint_eval.h"

int main(int argc, char** argv) {
  namespace learner = socnav::learner;
  namespace process = socnav::common::process;
  const std::string name = "socnav-eval";

  CLI::App app{"socnav eval: Table II and trajectory pictures of a learner checkpoint"};
  process::CommonOptions common;
  learner::CheckpointEvalOptions options;
  uint64_t seed = 0;
  app.add_option("--config", common.config_path, "config file (protobuf text format)")->required();
  app.add_option("--checkpoint", options.checkpoint, "learner checkpoint (ckpt-*.bundle)")
      ->required();
  app.add_option("--rounds", options.rounds, "episodes per scenario (default 20)")
      ->check(CLI::Range(1u, 100000u));
  CLI::Option* seed_option =
      app.add_option("--seed", seed, "evaluation seed (default: the learner's, from run.seed)");
  app.add_option("--out", options.out_dir,
                 "output folder (default: the checkpoint path without .bundle, plus -eval)");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;
  if (seed_option->count() > 0) options.seed = seed;
  if (options.out_dir.empty()) {
    std::filesystem::path out(options.checkpoint);
    out.replace_extension();
    options.out_dir = out.string() + "-eval";
  }

  torch::Device device(torch::kCPU);
  const std::optional<socnav::config::Config> cfg =
      process::LoadProcessConfig(name, &common, [&](const socnav::config::Config& c) {
        device = socnav::common::nn::ApplyComputeConfig(c.compute());
      });
  if (!cfg) return process::kExitBadConfig;

  return process::RunReportingFailure(name, [&] {
    const learner::CheckpointEvalReport report = learner::EvaluateCheckpoint(*cfg, options, device);
    std::printf("%s (%llu updates, %llu env steps)\n\n%s\nwrote %zu files under %s\n",
                options.checkpoint.c_str(), static_cast<unsigned long long>(report.result.updates),
                static_cast<unsigned long long>(report.result.env_steps),
                report.tables.markdown.c_str(), report.files.size(), options.out_dir.c_str());
    return process::kExitOk;
  });
}
