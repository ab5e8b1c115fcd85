// socnav-predict: the paper's Table I from a replay log: real k-step sequences, the obstacle-map
// world models (LEAN and SEED) and the angle-range LSTM trained on the same transitions until
// their held-out losses stop improving, k-step prediction errors on held-back episodes next to
// the empty map, the newest map and the kinematic copy; prints the table and writes table1.md,
// table1.csv and table1_training.csv under --out.
// Exit codes: 0 done, 1 unusable replay log or runtime failure, 2 bad config or arguments.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>

#include "common/config_loader.h"
#include "common/nn/compute.h"
#include "common/process/process_main.h"
#include "modelserver/prediction_study.h"

int main(int argc, char** argv) {
  namespace modelserver = socnav::modelserver;
  namespace process = socnav::common::process;
  const std::string name = "socnav-predict";

  CLI::App app{"socnav predict: Table I, k-step prediction error of obstacle maps vs angle range"};
  process::CommonOptions common;
  modelserver::PredictionStudyOptions options;
  std::string replay_dir;
  std::string out_dir;
  app.add_option("--config", common.config_path, "config file (protobuf text format)")->required();
  app.add_option("--replay-dir", replay_dir, "the replay's segment log (<run-dir>/replay)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--out", out_dir,
                 "output folder for table1.md, table1.csv and table1_training.csv")
      ->required();
  app.add_option("--k", options.steps, "open-loop prediction steps (default 5)")
      ->check(CLI::Range(int64_t{1}, int64_t{1000}));
  app.add_option("--max-sequences", options.max_sequences,
                 "k-step sequences kept of the log's, drawn with --seed (default 2000)")
      ->check(CLI::Range(int64_t{3}, int64_t{100000000}));
  app.add_option("--max-epochs", options.max_epochs, "bound on each training (default 200)")
      ->check(CLI::Range(int64_t{1}, int64_t{1000000}));
  app.add_option("--patience", options.patience,
                 "epochs in a row without a new best held-out loss that end a training "
                 "(default 10)")
      ->check(CLI::Range(int64_t{1}, int64_t{1000000}));
  app.add_option("--min-epochs", options.min_epochs,
                 "epochs every training runs before --patience may end it (default 10)")
      ->check(CLI::Range(int64_t{0}, int64_t{1000000}));
  app.add_option("--seed", options.seed,
                 "sequence draw, episode split, batch order and initial weights (default 1)");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;

  const std::optional<socnav::config::Config> cfg =
      process::LoadProcessConfig(name, &common, [&](const socnav::config::Config& c) {
        if (c.encoder().kind() != socnav::config::OBSTACLE_MAP) {
          throw socnav::common::ConfigError(common.config_path +
                                            ": encoder.kind: the world model needs OBSTACLE_MAP");
        }
        socnav::common::nn::ApplyComputeConfig(c.compute());
      });
  if (!cfg) return process::kExitBadConfig;

  return process::RunReportingFailure(name, [&] {
    const modelserver::PredictionStudyReport report =
        modelserver::RunPredictionStudy(*cfg, replay_dir, options);
    std::printf("%s", modelserver::FormatPredictionMarkdown(report).c_str());
    for (const std::string& path : modelserver::WritePredictionTables(report, out_dir)) {
      std::printf("wrote %s\n", path.c_str());
    }
    return process::kExitOk;
  });
}
