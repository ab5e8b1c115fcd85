// socnav-eval as a process: a corrupt checkpoint exits 1 with one line naming the file and the
// problem, a bad config exits 2, a real checkpoint gives the library's Table II, and
// `--checkpoint best` is the run's best.bundle.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/config_loader.h"
#include "learner/checkpoint_eval.h"
#include "learner/learner.h"
#include "tests/learner/learner_test_util.h"
#include "tests/support/child_process.h"
#include "tests/support/read_file.h"
#include "tests/support/scratch_dir.h"

namespace socnav::learner {
namespace {

using test_support::ReadText;

namespace fs = std::filesystem;
using test_support::ChildProcess;
using test_support::ExitCode;
using test_support::FreshDir;

config::Config EvalConfig() {
  config::Config cfg = testing::TinyConfig();
  cfg.mutable_learner()->set_eval_every(0);
  return cfg;
}

std::string WriteConfig(const fs::path& dir) {
  const fs::path path = dir / "eval.textproto";
  std::ofstream(path) << common::ConfigToText(EvalConfig());
  return path.string();
}

TEST(SocnavEvalProcess, ACorruptCheckpointExitsOneWithOneLineNamingIt) {
  const fs::path dir = FreshDir("learner", "eval_corrupt");
  const std::string cfg = WriteConfig(dir);
  const std::string checkpoint = (dir / "ckpt-000000000007.bundle").string();
  std::ofstream(checkpoint) << "not a bundle at all";
  ChildProcess eval({SOCNAV_EVAL_BIN, "--config", cfg, "--checkpoint", checkpoint, "--rounds", "1"},
                    (dir / "log.txt").string());
  EXPECT_EQ(ExitCode(eval.Wait(std::chrono::seconds(60))), 1) << eval.Log();
  const std::string log = eval.Log();
  EXPECT_EQ(log.rfind("socnav-eval: \"" + checkpoint + "\": ", 0), 0u) << log;
  EXPECT_NE(log.find("truncated or not a TensorBundle"), std::string::npos) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  EXPECT_FALSE(fs::exists(dir / "ckpt-000000000007-eval"));

  ChildProcess missing(
      {SOCNAV_EVAL_BIN, "--config", cfg, "--checkpoint", (dir / "nothing.bundle").string()},
      (dir / "missing.txt").string());
  EXPECT_EQ(ExitCode(missing.Wait(std::chrono::seconds(60))), 1) << missing.Log();
  EXPECT_NE(missing.Log().find((dir / "nothing.bundle").string()), std::string::npos)
      << missing.Log();
}

TEST(SocnavEvalProcess, BadConfigExitsTwo) {
  const fs::path dir = FreshDir("learner", "eval_badcfg");
  std::ofstream(dir / "bad.textproto") << "map { frames: 0 }\n";
  ChildProcess eval({SOCNAV_EVAL_BIN, "--config", (dir / "bad.textproto").string(), "--checkpoint",
                     (dir / "x.bundle").string()},
                    (dir / "log.txt").string());
  EXPECT_EQ(ExitCode(eval.Wait(std::chrono::seconds(60))), 2) << eval.Log();
  EXPECT_NE(eval.Log().find("socnav-eval: bad config:"), std::string::npos) << eval.Log();
}

TEST(SocnavEvalProcess, WritesTheLibrarysTableForACheckpoint) {
  const fs::path dir = FreshDir("learner", "eval_ok");
  const std::string cfg_path = WriteConfig(dir);
  const config::Config cfg = EvalConfig();
  std::string checkpoint;
  {
    Learner learner(cfg, {(dir / "run").string(), false, false}, torch::kCPU,
                    [](const common::nn::PolicyActor&, uint64_t) {});
    learner.Start();
    checkpoint = learner.Checkpoint();
  }
  const fs::path out = dir / "out";
  ChildProcess eval({SOCNAV_EVAL_BIN, "--config", cfg_path, "--checkpoint", checkpoint, "--rounds",
                     "1", "--out", out.string()},
                    (dir / "log.txt").string());
  ASSERT_EQ(ExitCode(eval.Wait(std::chrono::seconds(120))), 0) << eval.Log();
  CheckpointEvalOptions options;
  options.checkpoint = checkpoint;
  options.rounds = 1;
  const CheckpointEvalReport report = EvaluateCheckpoint(cfg, options, torch::kCPU);
  EXPECT_EQ(ReadText(out / "table.csv"), report.tables.csv);
  EXPECT_NE(eval.Log().find(report.tables.markdown), std::string::npos) << eval.Log();
  EXPECT_TRUE(fs::exists(out / "trajectories-crossing.png"));
}

TEST(SocnavEvalProcess, CheckpointBestIsTheRunsBestBundle) {
  const fs::path dir = FreshDir("learner", "eval_best");
  const std::string cfg_path = WriteConfig(dir);
  config::Config cfg = EvalConfig();
  cfg.mutable_learner()->set_eval_every(1);
  cfg.mutable_learner()->set_eval_rounds(1);
  const fs::path run = dir / "run";
  {
    Learner learner(cfg, {run.string(), false, false}, torch::kCPU,
                    [](const common::nn::PolicyActor&, uint64_t) {});
    learner.Start();
    learner.Finish();  // evaluates the start's policy: the first evaluation is the best
  }
  const fs::path best = run / "checkpoints" / "best.bundle";
  ASSERT_TRUE(fs::exists(best));
  ChildProcess eval({SOCNAV_EVAL_BIN, "--config", cfg_path, "--checkpoint", "best", "--run-dir",
                     run.string(), "--rounds", "1"},
                    (dir / "log.txt").string());
  ASSERT_EQ(ExitCode(eval.Wait(std::chrono::seconds(120))), 0) << eval.Log();
  EXPECT_EQ(eval.Log().rfind(best.string() + " (0 updates", 0), 0u) << eval.Log();
  EXPECT_TRUE(fs::exists(run / "checkpoints" / "best-eval" / "table.csv"));

  ChildProcess none({SOCNAV_EVAL_BIN, "--config", cfg_path, "--checkpoint", "best", "--run-dir",
                     (dir / "empty").string()},
                    (dir / "none.txt").string());
  EXPECT_EQ(ExitCode(none.Wait(std::chrono::seconds(60))), 1) << none.Log();
  EXPECT_NE(none.Log().find((dir / "empty" / "checkpoints" / "best.bundle").string()),
            std::string::npos)
      << none.Log();
}

}  // namespace
}  // namespace socnav::learner
