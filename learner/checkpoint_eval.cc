#include "learner/checkpoint_eval.h"

#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <utility>

#include "common/text_file.h"
#include "learner/checkpoint.h"
#include "learner/evaluation.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;

}  // namespace

CheckpointEvalReport EvaluateCheckpoint(const config::Config& cfg,
                                        const CheckpointEvalOptions& options,
                                        torch::Device device) {
  if (options.rounds == 0) throw std::invalid_argument("socnav-eval: rounds must be at least 1");
  CheckpointCounters counters;
  const std::shared_ptr<common::nn::PolicyActor> actor =
      LoadCheckpointActor(cfg, options.checkpoint, &counters);
  actor->to(device);
  const uint64_t seed = options.seed.value_or(DefaultEvalSeed(cfg));
  CheckpointEvalReport report;
  report.result = EvaluatePolicy(cfg, *actor, device, options.rounds, seed);
  report.result.updates = counters.updates;
  report.result.env_steps = counters.env_inserts;
  report.result.policy_version = counters.policy_version;
  report.tables = FormatEvalTables(report.result);
  if (options.out_dir.empty()) return report;

  const fs::path dir(options.out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw std::runtime_error(fmt::format("{}: cannot create: {}", options.out_dir, ec.message()));
  }
  common::WriteTextFile((dir / "table.csv").string(), report.tables.csv);
  report.files.push_back((dir / "table.csv").string());
  common::WriteTextFile(
      (dir / "table.md").string(),
      fmt::format("# {} ({} updates, {} env steps, policy version {})\n\nDeterministic actor "
                  "(no exploration noise), {} rounds per scenario x every agent, seed {}, "
                  "encoder {}.\n\n{}",
                  options.checkpoint, counters.updates, counters.env_inserts,
                  counters.policy_version, options.rounds, seed,
                  config::EncoderKind_Name(cfg.encoder().kind()), report.tables.markdown));
  report.files.push_back((dir / "table.md").string());
  for (std::string& png : WriteTrajectoryPngs(dir.string(), "trajectories-", report.result)) {
    report.files.push_back(std::move(png));
  }
  return report;
}

}  // namespace socnav::learner
