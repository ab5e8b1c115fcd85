// The learner's TensorBoard events: a short run with two evaluations writes
// <run>/tb/learner/events.out.tfevents.*, whose evaluation scalars (per scenario and their mean)
// equal curve.csv's rows at the same env steps and whose first training scalars are the first
// update's; read back with the framing CRCs checked.
#include "learner/tensorboard_sink.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/tensorboard/event_reader.h"
#include "learner/learner.h"
#include "tests/learner/learner_test_util.h"
#include "tests/support/scratch_dir.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;
namespace tb = common::tensorboard;
using test_support::FreshDir;
using testing::MakeSample;
using testing::TinyConfig;

// The scalars of `scalars` by (tag, step); a repeated (tag, step) fails the test.
std::map<std::pair<std::string, int64_t>, float> ByTagAndStep(
    const std::vector<tb::ScalarEvent>& scalars) {
  std::map<std::pair<std::string, int64_t>, float> by;
  for (const tb::ScalarEvent& s : scalars) {
    EXPECT_TRUE(by.emplace(std::make_pair(s.tag, s.step), s.value).second) << s.tag << s.step;
  }
  return by;
}

TEST(LearnerTensorBoard, ARunWritesItsEvaluationsAndTrainingStatsAgainstEnvSteps) {
  config::Config cfg = TinyConfig();
  cfg.mutable_learner()->set_eval_every(2);
  cfg.mutable_learner()->set_eval_rounds(1);
  const fs::path run = FreshDir("learner", "tensorboard");
  Td3UpdateStats first;
  {
    Learner learner(cfg, {run.string(), false, false}, torch::kCPU,
                    [](const common::nn::PolicyActor&, uint64_t) {});
    learner.Start();
    const std::vector<replay::TransitionSample> real = {MakeSample(cfg, 1, false, false)};
    first = learner.Train(real, {}, 100);
    learner.Train(real, {}, 200);  // evaluates at 200 env steps
    learner.Train(real, {}, 300);
    learner.Finish();  // evaluates at 300
  }
  const std::vector<std::string> files = tb::EventFilesIn((run / "tb" / "learner").string());
  ASSERT_EQ(files.size(), 1u);
  const std::vector<tensorflow::Event> events = tb::ReadEvents(files[0]);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0].file_version(), "brain.Event:2");
  const auto scalars = ByTagAndStep(tb::ScalarsOf(events));

  const std::vector<CurvePoint> curve = ReadCurve((run / "eval" / "curve.csv").string());
  ASSERT_EQ(curve.size(), 8u);  // 4 scenarios at 200 and at 300 env steps
  // curve.csv holds rates to 4 decimals and returns to 6 digits; the events hold floats.
  const auto expect_scalar = [&](const std::string& tag, int64_t step, double value) {
    const auto it = scalars.find({tag, step});
    ASSERT_NE(it, scalars.end()) << tag << " at " << step;
    EXPECT_NEAR(it->second, value, 1e-4 + 1e-5 * std::abs(value)) << tag << " at " << step;
  };
  const auto expect_metrics = [&](const std::string& group, const auto& row, int64_t step) {
    expect_scalar("eval/" + group + "/success_rate", step, row.success_rate);
    expect_scalar("eval/" + group + "/collision_rate", step, row.collision_rate);
    expect_scalar("eval/" + group + "/timeout_rate", step, row.timeout_rate);
    expect_scalar("eval/" + group + "/mean_return", step, row.mean_return);
  };
  for (const CurvePoint& p : curve)
    expect_metrics(p.scenario, p, static_cast<int64_t>(*p.env_steps));
  const std::vector<EvalScore> scores = ScoresOf(curve);
  ASSERT_EQ(scores.size(), 2u);
  for (const EvalScore& s : scores) expect_metrics("mean", s, static_cast<int64_t>(*s.env_steps));

  expect_scalar("train/critic_loss", 100, first.critic_loss);
  expect_scalar("train/mean_q", 100, first.mean_q);
}

}  // namespace
}  // namespace socnav::learner
