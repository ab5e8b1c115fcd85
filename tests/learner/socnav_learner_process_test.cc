// socnav-learner as a process: a bad config exits 2 with one line (a model-free encoder asking
// for imagined items too), a resume with only unusable checkpoints exits 1 naming them, and
// against a real socnav-replay that has nothing to sample yet it waits, then stops on SIGTERM
// with a checkpoint and a final evaluation written.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "common/config_loader.h"
#include "learner/checkpoint.h"
#include "tests/learner/learner_test_util.h"
#include "tests/support/child_process.h"
#include "tests/support/identities.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/wait_until.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;
using test_support::ChildProcess;
using test_support::ExitCode;
using test_support::FreshDir;
using test_support::WaitUntil;

// The tiny config on DDS domain `domain` with the run's weights keys (made in dir/keys, as
// deploy/launch.sh does), written into `dir`; returns its path.
std::string WriteConfig(const fs::path& dir, uint32_t domain) {
  config::Config cfg = testing::TinyConfig();
  cfg.mutable_signing()->set_key_directory(test_support::MakeWeightsKeys(dir.string()));
  cfg.mutable_dds()->set_domain_id(domain);
  cfg.mutable_learner()->set_eval_rounds(1);
  cfg.mutable_learner()->set_eval_every(100);
  cfg.mutable_replay()->set_min_size_to_sample(1000);
  const fs::path path = dir / "learner.textproto";
  std::ofstream(path) << common::ConfigToText(cfg);
  return path.string();
}

TEST(SocnavLearnerProcess, BadConfigExitsTwoWithOneLine) {
  const fs::path dir = FreshDir("learner", "badcfg");
  std::ofstream(dir / "bad.textproto") << "learner { publish_every: 0 }\n";
  ChildProcess learner({SOCNAV_LEARNER_BIN, "--config", (dir / "bad.textproto").string()},
                       (dir / "log.txt").string());
  EXPECT_EQ(ExitCode(learner.Wait(std::chrono::seconds(60))), 2) << learner.Log();
  EXPECT_NE(learner.Log().find("socnav-learner: bad config:"), std::string::npos) << learner.Log();
  EXPECT_NE(learner.Log().find("publish_every"), std::string::npos) << learner.Log();
}

TEST(SocnavLearnerProcess, AModelFreeEncoderWithImaginedItemsIsABadConfig) {
  const fs::path dir = FreshDir("learner", "baseline_ratio");
  std::ofstream(dir / "fdmca.textproto")
      << "encoder { kind: RAW_SCANS raw_frames: 3 }\nmbpo { real_ratio: 0.5 }\n";
  ChildProcess learner({SOCNAV_LEARNER_BIN, "--config", (dir / "fdmca.textproto").string()},
                       (dir / "log.txt").string());
  EXPECT_EQ(ExitCode(learner.Wait(std::chrono::seconds(60))), 2) << learner.Log();
  EXPECT_NE(learner.Log().find("socnav-learner: bad config: learner: encoder.kind RAW_SCANS with "
                               "mbpo.real_ratio 0.5 < 1"),
            std::string::npos)
      << learner.Log();
}

TEST(SocnavLearnerProcess, ResumeWithOnlyBadCheckpointsExitsOneNamingThem) {
  const fs::path dir = FreshDir("learner", "badckpt");
  const std::string cfg = WriteConfig(dir, 161);
  fs::create_directories(dir / "run" / "checkpoints");
  std::ofstream(dir / "run" / "checkpoints" / "ckpt-000000000010.bundle") << "not a bundle";
  ChildProcess learner({SOCNAV_LEARNER_BIN, "--config", cfg, "--run-dir", (dir / "run").string(),
                        "--resume", "--duration-s", "5"},
                       (dir / "log.txt").string());
  EXPECT_EQ(ExitCode(learner.Wait(std::chrono::seconds(120))), 1) << learner.Log();
  EXPECT_NE(learner.Log().find("ckpt-000000000010.bundle"), std::string::npos) << learner.Log();
  EXPECT_TRUE(fs::exists(dir / "run" / "checkpoints" / "ckpt-000000000010.bundle"));
}

TEST(SocnavLearnerProcess, WaitsForTheReplayAndCheckpointsOnSigterm) {
  const fs::path dir = FreshDir("learner", "sigterm");
  const std::string cfg = WriteConfig(dir, 160);
  const std::string run = (dir / "run").string();
  ChildProcess replay({SOCNAV_REPLAY_BIN, "--config", cfg, "--run-dir", run},
                      (dir / "replay.txt").string());
  ChildProcess learner({SOCNAV_LEARNER_BIN, "--config", cfg, "--run-dir", run},
                       (dir / "learner.txt").string());
  const auto logs = [&] { return learner.Log() + "\n--- replay\n" + replay.Log(); };
  ASSERT_TRUE(WaitUntil(
      [&] {
        return learner.Log().find("training on DDS domain 160") != std::string::npos ||
               !learner.Running();
      },
      std::chrono::seconds(120)))
      << "the learner did not start training within 120 s\n"
      << logs();
  ASSERT_TRUE(learner.Running()) << logs();
  const int status = learner.Stop(SIGTERM, std::chrono::seconds(120));
  replay.Stop(SIGTERM);
  EXPECT_EQ(ExitCode(status), 0) << logs();
  // It waited: the replay had nothing to sample (min size 1000), so no update was made.
  EXPECT_NE(learner.Log().find("stopped: 0 updates"), std::string::npos) << logs();
  const std::vector<std::string> files =
      CheckpointStore((dir / "run" / "checkpoints").string()).List();
  ASSERT_EQ(files.size(), 1u) << learner.Log();
  EXPECT_EQ(fs::path(files[0]).filename(), "ckpt-000000000000.bundle");
  EXPECT_TRUE(fs::exists(dir / "run" / "eval" / "eval-0.md")) << learner.Log();
  EXPECT_TRUE(fs::exists(dir / "run" / "eval" / "learning_curve.png"));
}

}  // namespace
}  // namespace socnav::learner
