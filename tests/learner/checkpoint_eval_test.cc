// socnav-eval's library: a checkpoint evaluated twice gives the same Table II, the same one the
// learner's own evaluation of that checkpoint wrote, with its counters, Markdown and pictures;
// another seed gives other episodes; a checkpoint of other networks is refused naming the file.
#include "learner/checkpoint_eval.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/weights/tensor_bundle.h"
#include "learner/learner.h"
#include "tests/learner/learner_test_util.h"
#include "tests/support/read_file.h"
#include "tests/support/scratch_dir.h"

namespace socnav::learner {
namespace {

using test_support::ReadText;

namespace fs = std::filesystem;
using test_support::FreshDir;
using testing::MakeImagined;
using testing::MakeSample;
using testing::TinyConfig;

// A learner on `cfg` trained 3 updates (the evaluation at 3 written on this thread), then
// checkpointed; returns the checkpoint's path.
std::string TrainEvaluateAndCheckpoint(const config::Config& cfg, const fs::path& run) {
  Learner learner(cfg, {run.string(), false, false}, torch::kCPU,
                  [](const common::nn::PolicyActor&, uint64_t) {});
  learner.Start();
  std::vector<replay::TransitionSample> real;
  for (uint32_t k = 1; k <= 4; ++k) real.push_back(MakeSample(cfg, k, k == 4, false));
  const std::vector<replay::ImaginedTransitionData> imagined =
      cfg.mbpo().real_ratio() < 1.0
          ? std::vector<replay::ImaginedTransitionData>{MakeImagined(cfg, 3, false)}
          : std::vector<replay::ImaginedTransitionData>{};
  for (int i = 0; i < 3; ++i) learner.Train(real, imagined, 40 + i);
  EXPECT_EQ(learner.counters().evaluations, 1u);
  return learner.Checkpoint();
}

class CheckpointEval : public ::testing::TestWithParam<config::EncoderKind> {};

TEST_P(CheckpointEval, GivesTheLearnersOwnNumbersEveryTime) {
  torch::manual_seed(4);
  config::Config cfg = TinyConfig();
  cfg.mutable_map()->set_frames(5);  // the angle-range trunk needs 5 rows
  cfg.mutable_encoder()->set_kind(GetParam());
  cfg.mutable_encoder()->set_angle_bins(60);
  if (GetParam() != config::OBSTACLE_MAP) cfg.mutable_mbpo()->set_real_ratio(1.0);
  cfg.mutable_learner()->set_eval_every(3);
  cfg.mutable_learner()->set_eval_rounds(2);
  // One directory per encoder: ctest runs the three cases as parallel processes.
  const fs::path run =
      FreshDir("learner", "checkpoint_eval_" + std::to_string(static_cast<int>(GetParam())));
  const std::string checkpoint = TrainEvaluateAndCheckpoint(cfg, run);
  const std::string learners_table = ReadText(run / "eval" / "eval-3.csv");
  ASSERT_FALSE(learners_table.empty());

  CheckpointEvalOptions options;
  options.checkpoint = checkpoint;
  options.rounds = 2;
  options.out_dir = (run / "socnav-eval").string();
  const CheckpointEvalReport a = EvaluateCheckpoint(cfg, options, torch::kCPU);
  options.out_dir = (run / "socnav-eval-again").string();
  const CheckpointEvalReport b = EvaluateCheckpoint(cfg, options, torch::kCPU);

  EXPECT_EQ(a.tables.csv, learners_table);
  EXPECT_EQ(b.tables.csv, a.tables.csv);
  EXPECT_EQ(b.result.returns, a.result.returns);
  EXPECT_EQ(ReadText(run / "socnav-eval" / "table.csv"), learners_table);
  EXPECT_EQ(a.result.updates, 3u);
  EXPECT_EQ(a.result.env_steps, 42u);
  EXPECT_EQ(a.result.episodes.size(), 4u * 2u * cfg.sim().num_agents());
  const std::string md = ReadText(run / "socnav-eval" / "table.md");
  EXPECT_NE(md.find(a.tables.markdown), std::string::npos) << md;
  EXPECT_NE(md.find("| passing |"), std::string::npos) << md;
  EXPECT_NE(ReadText(run / "eval" / "eval-3.md").find(a.tables.markdown), std::string::npos);
  for (const char* scenario : {"passing", "towards", "crossing", "random"}) {
    const fs::path png = run / "socnav-eval" / (std::string("trajectories-") + scenario + ".png");
    const cv::Mat img = cv::imread(png.string());
    ASSERT_FALSE(img.empty()) << png;
    EXPECT_LT(cv::mean(img)[0], 254.0) << png;  // paths drawn on the white background
  }
  EXPECT_EQ(a.files.size(), 6u);
  ASSERT_EQ(a.result.trajectories.size(), 4u);
  for (const EvalTrajectory& t : a.result.trajectories) {
    ASSERT_EQ(t.paths.size(), cfg.sim().num_agents());
    EXPECT_GT(t.paths[0].size(), 1u) << t.scenario;
  }

  options.seed = 12345;
  options.out_dir.clear();
  const CheckpointEvalReport other = EvaluateCheckpoint(cfg, options, torch::kCPU);
  EXPECT_TRUE(other.files.empty());
  EXPECT_NE(other.result.returns, a.result.returns) << "another seed, other episodes";
}

INSTANTIATE_TEST_SUITE_P(Encoders, CheckpointEval,
                         ::testing::Values(config::OBSTACLE_MAP, config::RAW_SCANS,
                                           config::ANGLE_RANGE));

TEST(CheckpointEvalErrors, OtherNetworksAreRefusedNamingTheFile) {
  config::Config cfg = TinyConfig();
  cfg.mutable_learner()->set_eval_every(0);
  const fs::path run = FreshDir("learner", "checkpoint_eval_mismatch");
  std::string checkpoint;
  {
    Learner learner(cfg, {run.string(), false, false}, torch::kCPU,
                    [](const common::nn::PolicyActor&, uint64_t) {});
    learner.Start();
    checkpoint = learner.Checkpoint();
  }
  config::Config other = cfg;
  other.mutable_policy()->set_head_hidden(12);
  CheckpointEvalOptions options;
  options.checkpoint = checkpoint;
  options.rounds = 1;
  try {
    EvaluateCheckpoint(other, options, torch::kCPU);
    FAIL() << "a checkpoint of other networks was accepted";
  } catch (const common::weights::BundleError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("\"" + checkpoint + "\": ", 0), 0u) << e.what();
  }
  options.rounds = 0;
  EXPECT_THROW(EvaluateCheckpoint(cfg, options, torch::kCPU), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::learner
