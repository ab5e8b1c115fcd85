// Evaluation: the actor on the four scenarios in-process, on seeds no training world uses, the
// per-evaluation CSV and Markdown tables, the appended curve (indexed by env steps too, with the
// success rate's standard error) and the learning-curve PNG with its best evaluation marked;
// curve files from before the env_steps and success_se columns still read; a bad curve row is
// named; how evaluations rank (Beats); round tick values.
#include "learner/evaluation.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <string>

#include "actors/actor_loop.h"
#include "learner/learner.h"
#include "learner/plot.h"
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

int Lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Evaluation, RunsEveryAgentOfEveryScenarioOnTheActor) {
  const config::Config cfg = TinyConfig();
  torch::manual_seed(1);
  common::nn::PolicyActor actor(cfg);
  const EvalResult a = EvaluatePolicy(cfg, actor, torch::kCPU, 1, 9);
  ASSERT_EQ(a.episodes.size(), 4u * cfg.sim().num_agents());
  ASSERT_EQ(a.returns.size(), a.episodes.size());
  std::set<std::string> scenarios;
  for (const sim::EpisodeMetrics& m : a.episodes) {
    scenarios.insert(m.scenario);
    EXPECT_GT(m.steps, 0u);
    EXPECT_LE(m.time_s, cfg.sim().time_limit_s() + 1e-9);
  }
  EXPECT_EQ(scenarios, (std::set<std::string>{"crossing", "passing", "random", "towards"}));
  // Deterministic actor and fixed seed: the same episodes again.
  const EvalResult b = EvaluatePolicy(cfg, actor, torch::kCPU, 1, 9);
  EXPECT_EQ(a.returns, b.returns);
  EXPECT_THROW(EvaluatePolicy(cfg, actor, torch::kCPU, 0, 9), std::invalid_argument);
  const EvalResult two = EvaluatePolicy(cfg, actor, torch::kCPU, 2, 9);
  ASSERT_EQ(two.rounds.size(), two.episodes.size());
  EXPECT_EQ(std::set<uint32_t>(two.rounds.begin(), two.rounds.end()), (std::set<uint32_t>{0, 1}));
}

// Held out: no evaluation episode's world seed is a training world's (DeriveSeed of the run seed,
// an actor and a world, or the robot's stream), for the run seeds, rounds and actors runs use.
TEST(Evaluation, EpisodeSeedsAreDisjointFromTrainingWorldSeeds) {
  std::set<uint64_t> training;
  for (uint64_t run_seed = 0; run_seed <= 16; ++run_seed) {
    for (uint32_t actor = 0; actor < 64; ++actor) {
      for (uint32_t world = 0; world < 64; ++world) {
        training.insert(actors::DeriveSeed(run_seed, actor, world));
      }
      training.insert(actors::DeriveSeed(run_seed, actor, 0xfffffffdu));
    }
  }
  config::Config cfg = TinyConfig();
  std::size_t checked = 0;
  for (uint64_t run_seed = 0; run_seed <= 16; ++run_seed) {
    cfg.mutable_run()->set_seed(run_seed);
    for (const config::ScenarioKind kind :
         {config::PASSING, config::TOWARDS, config::CROSSING, config::RANDOM}) {
      for (uint32_t round = 0; round < 200; ++round) {
        const uint64_t seed = EpisodeSeed(DefaultEvalSeed(cfg), kind, round);
        EXPECT_EQ(training.count(seed), 0u) << "run seed " << run_seed << " round " << round;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 17u * 4 * 200);
}

// An evaluation of two rounds x two agents per scenario with `successes[s]` of scenario s's four
// agent-episodes successful (round 0's first), the rest collisions.
EvalResult ScriptedResult(const std::vector<int>& successes) {
  EvalResult result;
  const char* scenarios[] = {"crossing", "passing", "random", "towards"};
  for (std::size_t s = 0; s < successes.size(); ++s) {
    for (int k = 0; k < 4; ++k) {
      sim::EpisodeMetrics m;
      m.scenario = scenarios[s];
      m.success = k < successes[s];
      m.collision = !m.success;
      m.steps = 10;
      result.episodes.push_back(m);
      result.returns.push_back(m.success ? 10.0 : -10.0);
      result.rounds.push_back(k / 2);
    }
  }
  return result;
}

TEST(EvalReport, TheSuccessRateCarriesItsStandardErrorOverRounds) {
  // crossing and passing: round 0's two agents succeed, round 1's do not: rates 100 and 0, s.e.
  // 50; random (all succeed) and towards (none): equal rounds, s.e. 0.
  const std::vector<CurvePoint> points = CurvePoints(ScriptedResult({2, 2, 4, 0}));
  ASSERT_EQ(points.size(), 4u);
  EXPECT_DOUBLE_EQ(points[0].success_rate, 50.0);
  EXPECT_NEAR(*points[0].success_se, 50.0, 1e-9);
  EXPECT_NEAR(*points[2].success_se, 0.0, 1e-9);
  const EvalScore score = ScoreOf(points);
  EXPECT_DOUBLE_EQ(score.success_rate, 50.0);
  EXPECT_DOUBLE_EQ(score.collision_rate, 50.0);
  // sqrt(50^2 + 50^2 + 0 + 0) / 4
  EXPECT_NEAR(*score.success_se, std::sqrt(5000.0) / 4, 1e-9);

  EvalResult one_round = ScriptedResult({2, 2, 4, 0});
  one_round.rounds.assign(one_round.episodes.size(), 0);
  EXPECT_FALSE(CurvePoints(one_round)[0].success_se.has_value());
  EXPECT_FALSE(ScoreOf(CurvePoints(one_round)).success_se.has_value());
}

TEST(EvalReport, BeatsRanksBySuccessThenFewerCollisionsThenReturn) {
  EvalScore incumbent;
  incumbent.success_rate = 50.0;
  incumbent.collision_rate = 20.0;
  incumbent.mean_return = 1.0;
  EvalScore candidate = incumbent;
  EXPECT_FALSE(Beats(candidate, incumbent)) << "a full tie keeps the incumbent";
  candidate.success_rate = 55.0;
  candidate.collision_rate = 40.0;
  EXPECT_TRUE(Beats(candidate, incumbent));
  EXPECT_FALSE(Beats(incumbent, candidate));
  candidate = incumbent;
  candidate.collision_rate = 10.0;
  candidate.mean_return = -5.0;
  EXPECT_TRUE(Beats(candidate, incumbent));
  candidate = incumbent;
  candidate.mean_return = 2.0;
  EXPECT_TRUE(Beats(candidate, incumbent));
  EXPECT_FALSE(Beats(incumbent, candidate));
}

TEST(Plot, RoundTicksCoverTheRangeInRoundSteps) {
  EXPECT_EQ(RoundTicks(0.0, 100.0, 5), (std::vector<double>{0, 20, 40, 60, 80, 100}));
  EXPECT_EQ(RoundTicks(0.0, 26568.0, 5), (std::vector<double>{0, 10000, 20000, 30000}));
  EXPECT_EQ(RoundTicks(-37.3, 0.0, 5), (std::vector<double>{-40, -30, -20, -10, 0}));
  EXPECT_EQ(RoundTicks(0.0, 9.0, 4), (std::vector<double>{0, 2.5, 5, 7.5, 10}));
  EXPECT_EQ(RoundTicks(3.0, 3.0, 5), (std::vector<double>{3.0}));
}

TEST(EvalReport, WritesTablesCurveAndPng) {
  const config::Config cfg = TinyConfig();
  torch::manual_seed(2);
  common::nn::PolicyActor actor(cfg);
  EvalResult result = EvaluatePolicy(cfg, actor, torch::kCPU, 1, 3);
  result.updates = 40;
  result.env_steps = 1234;
  result.policy_version = 5;
  const fs::path dir = FreshDir("learner", "report");
  const std::vector<std::string> files = WriteEvalReport(dir.string(), result, cfg.metrics());
  EXPECT_EQ(files.size(), 4u);
  const std::string csv = ReadText(dir / "eval-40.csv");
  EXPECT_EQ(Lines(csv), 5) << csv;  // header + 4 scenarios
  const std::string md = ReadText(dir / "eval-40.md");
  EXPECT_NE(md.find("40 updates, 1234 env steps (policy version 5)"), std::string::npos) << md;
  EXPECT_NE(md.find("| towards |"), std::string::npos) << md;
  EXPECT_NE(md.find(sim::FormatMarkdown(sim::Summarize(result.episodes))), std::string::npos);
  EXPECT_NE(md.find(sim::FormatTable(sim::Summarize(result.episodes), cfg.metrics())),
            std::string::npos);
  EXPECT_EQ(Lines(ReadText(dir / "curve.csv")), 5);
  EXPECT_EQ(ReadText(dir / "curve.csv")
                .rfind("updates,scenario,episodes,success_rate,collision_rate,timeout_rate,"
                       "mean_return,env_steps,success_se\n",
                       0),
            0u);

  result.updates = 80;
  result.env_steps = 2500;
  WriteEvalReport(dir.string(), result, cfg.metrics());
  const std::vector<CurvePoint> curve = ReadCurve((dir / "curve.csv").string());
  ASSERT_EQ(curve.size(), 8u);
  EXPECT_EQ(curve[0].updates, 40u);
  EXPECT_EQ(curve[7].updates, 80u);
  EXPECT_EQ(curve[0].env_steps, 1234u);
  EXPECT_EQ(curve[7].env_steps, 2500u);
  const std::vector<CurvePoint> points = CurvePoints(result);
  EXPECT_NEAR(curve[4].mean_return, points[0].mean_return,
              1e-4 * (1 + std::abs(points[0].mean_return)));
  const cv::Mat png = cv::imread((dir / "learning_curve.png").string());
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 1000);
  EXPECT_EQ(png.rows, 400);
  EXPECT_LT(cv::mean(png)[0], 254.0);  // something drawn on the white background
}

TEST(EvalReport, ACurveWithoutEnvStepsStillReadsAndGrows) {
  const fs::path dir = FreshDir("learner", "oldcurve");
  fs::create_directories(dir);
  std::ofstream(dir / "curve.csv")
      << "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return\n"
      << "10,towards,4,50,25,25,1.5\n";
  std::vector<CurvePoint> curve = ReadCurve((dir / "curve.csv").string());
  ASSERT_EQ(curve.size(), 1u);
  EXPECT_EQ(curve[0].updates, 10u);
  EXPECT_FALSE(curve[0].env_steps.has_value());
  EXPECT_DOUBLE_EQ(curve[0].mean_return, 1.5);

  // A resumed run appends rows with env steps; the PNG falls back to updates for the mix.
  const config::Config cfg = TinyConfig();
  torch::manual_seed(2);
  common::nn::PolicyActor actor(cfg);
  EvalResult result = EvaluatePolicy(cfg, actor, torch::kCPU, 1, 3);
  result.updates = 20;
  result.env_steps = 300;
  WriteEvalReport(dir.string(), result, cfg.metrics());
  curve = ReadCurve((dir / "curve.csv").string());
  ASSERT_EQ(curve.size(), 5u);
  EXPECT_FALSE(curve[0].env_steps.has_value());
  EXPECT_EQ(curve[4].env_steps, 300u);
  EXPECT_FALSE(cv::imread((dir / "learning_curve.png").string()).empty());
}

TEST(EvalReport, ACurveWithoutSuccessErrorsStillReadsAndTheNewRowsCarryThem) {
  const fs::path dir = FreshDir("learner", "curve_se");
  fs::create_directories(dir);
  std::ofstream(dir / "curve.csv")
      << "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return,"
         "env_steps\n"
      << "10,towards,4,50,25,25,1.5,100\n";
  EvalResult result = ScriptedResult({2, 2, 4, 0});
  result.updates = 20;
  result.env_steps = 200;
  WriteEvalReport(dir.string(), result, TinyConfig().metrics(), 20);
  const std::vector<CurvePoint> curve = ReadCurve((dir / "curve.csv").string());
  ASSERT_EQ(curve.size(), 5u);
  EXPECT_EQ(curve[0].env_steps, 100u);
  EXPECT_FALSE(curve[0].success_se.has_value());
  ASSERT_TRUE(curve[1].success_se.has_value());
  EXPECT_NEAR(*curve[1].success_se, 50.0, 1e-3);
  const std::vector<EvalScore> scores = ScoresOf(curve);
  ASSERT_EQ(scores.size(), 2u);
  EXPECT_EQ(scores[0].updates, 10u);
  EXPECT_EQ(scores[1].updates, 20u);
  EXPECT_DOUBLE_EQ(scores[1].success_rate, 50.0);
}

TEST(EvalReport, TheLearningCurveMarksTheBestEvaluation) {
  std::vector<CurvePoint> points;
  for (uint64_t u : {10, 20, 30}) {
    for (const char* scenario : {"passing", "towards"}) {
      CurvePoint p;
      p.updates = u;
      p.env_steps = 100 * u;
      p.scenario = scenario;
      p.episodes = 8;
      p.success_rate = u == 20 ? 80.0 : 40.0;
      p.success_se = 10.0;
      points.push_back(p);
    }
  }
  const fs::path dir = FreshDir("learner", "curve_best");
  DrawLearningCurve(points, (dir / "plain.png").string());
  DrawLearningCurve(points, (dir / "best.png").string(), 20);
  DrawLearningCurve(points, (dir / "other.png").string(), 30);
  const cv::Mat plain = cv::imread((dir / "plain.png").string());
  const cv::Mat best = cv::imread((dir / "best.png").string());
  const cv::Mat other = cv::imread((dir / "other.png").string());
  ASSERT_FALSE(plain.empty());
  EXPECT_GT(cv::norm(plain, best, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(best, other, cv::NORM_L1), 0.0);
  // The right panel (mean return) has no marker.
  const cv::Rect right(500, 0, 500, 400);
  EXPECT_EQ(cv::norm(plain(right), best(right), cv::NORM_L1), 0.0);
}

TEST(EvalReport, TheCurveIsDrawnAgainstEnvSteps) {
  // The same success rates at the same updates, with env steps growing unlike updates: the
  // picture changes with the env steps, so they are the x axis.
  std::vector<CurvePoint> points;
  for (uint64_t u : {10, 20, 30}) {
    CurvePoint p;
    p.updates = u;
    p.scenario = "towards";
    p.episodes = 4;
    p.success_rate = 3.0 * u;
    p.mean_return = 0.1 * u;
    points.push_back(p);
  }
  const fs::path dir = FreshDir("learner", "curve_x");
  const auto draw = [&](const std::vector<uint64_t>& env_steps, const std::string& name) {
    std::vector<CurvePoint> with = points;
    for (std::size_t i = 0; i < with.size(); ++i) with[i].env_steps = env_steps[i];
    DrawLearningCurve(with, (dir / name).string());
    return cv::imread((dir / name).string());
  };
  const cv::Mat early = draw({100, 900, 1000}, "early.png");
  const cv::Mat late = draw({100, 200, 1000}, "late.png");
  const cv::Mat again = draw({100, 900, 1000}, "again.png");
  ASSERT_FALSE(early.empty());
  EXPECT_GT(cv::norm(early, late, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(early, again, cv::NORM_L1), 0.0);
}

TEST(EvalReport, ABadCurveRowIsNamed) {
  const fs::path dir = FreshDir("learner", "badcurve");
  fs::create_directories(dir);
  std::ofstream(dir / "curve.csv")
      << "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return\n"
      << "10,towards,4,50,25,25,1.5\n"
      << "20,towards,four,50,25,25,1.5\n";
  try {
    ReadCurve((dir / "curve.csv").string());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("curve.csv:3:"), std::string::npos) << e.what();
  }
}

TEST(LearnerEvaluation, EvaluatesEveryEvalEveryUpdatesAndAtTheEnd) {
  config::Config cfg = TinyConfig();
  cfg.mutable_learner()->set_eval_every(2);
  cfg.mutable_learner()->set_eval_rounds(1);
  const fs::path run = FreshDir("learner", "learner_eval");
  Learner learner(cfg, {run.string(), false, true}, torch::kCPU,
                  [](const common::nn::PolicyActor&, uint64_t) {});
  learner.Start();
  const std::vector<replay::TransitionSample> real = {MakeSample(cfg, 1, false, false)};
  const std::vector<replay::ImaginedTransitionData> imagined = {
      MakeImagined(cfg, 3, false), MakeImagined(cfg, 5, false), MakeImagined(cfg, 7, true)};
  for (int i = 0; i < 3; ++i) learner.Train(real, imagined, 100 * (i + 1));
  learner.Finish();  // waits for the background evaluation at 2, then evaluates at 3
  EXPECT_EQ(learner.counters().evaluations, 2u);
  const std::vector<CurvePoint> curve = ReadCurve((run / "eval" / "curve.csv").string());
  ASSERT_EQ(curve.size(), 8u);
  EXPECT_EQ(curve[0].updates, 2u);
  EXPECT_EQ(curve[0].env_steps, 200u);  // the env inserts seen by then
  EXPECT_EQ(curve[7].updates, 3u);
  EXPECT_EQ(curve[7].env_steps, 300u);
  EXPECT_TRUE(fs::exists(run / "eval" / "eval-2.csv"));
  EXPECT_TRUE(fs::exists(run / "eval" / "eval-3.md"));
  EXPECT_TRUE(fs::exists(run / "eval" / "learning_curve.png"));
}

TEST(LearnerEvaluation, EvaluatesEachTimeTheEnvStepsPassAMultipleAndStopsAtTheBudget) {
  config::Config cfg = TinyConfig();
  cfg.mutable_learner()->set_eval_every(0);
  cfg.mutable_learner()->set_eval_every_env_steps(250);
  cfg.mutable_learner()->set_max_env_steps(600);
  cfg.mutable_learner()->set_eval_rounds(1);
  const fs::path run = FreshDir("learner", "learner_eval_env_steps");
  Learner learner(cfg, {run.string(), false, false}, torch::kCPU,
                  [](const common::nn::PolicyActor&, uint64_t) {});
  learner.Start();
  const std::vector<replay::TransitionSample> real = {MakeSample(cfg, 1, false, false)};
  uint64_t updates = 0;
  for (const uint64_t env : {100, 200, 300, 400, 500, 550, 600, 700}) {
    if (learner.done()) break;
    learner.Train(real, {}, env);
    ++updates;
  }
  EXPECT_EQ(updates, 7u);  // done once 600 env steps were stored
  learner.Finish();
  const std::vector<CurvePoint> curve = ReadCurve((run / "eval" / "curve.csv").string());
  std::vector<uint64_t> at;
  for (const CurvePoint& p : curve) {
    if (at.empty() || at.back() != *p.env_steps) at.push_back(*p.env_steps);
  }
  // Past 250 (at 300) and 500 (at 500); the final evaluation at 600.
  EXPECT_EQ(at, (std::vector<uint64_t>{300, 500, 600}));
}

TEST(LearnerEvaluation, UnderStrictTheBudgetIsTheUpdatesItsEnvStepsGive) {
  config::Config cfg = TinyConfig();
  cfg.mutable_learner()->set_eval_every(0);
  cfg.mutable_learner()->set_max_env_steps(104);
  cfg.mutable_replay()->set_min_size_to_sample(100);
  cfg.mutable_mbpo()->set_schedule(config::STRICT);
  cfg.mutable_mbpo()->set_updates_per_step(3);
  Learner learner(cfg, {FreshDir("learner", "learner_strict_budget").string(), false, false},
                  torch::kCPU, [](const common::nn::PolicyActor&, uint64_t) {});
  learner.Start();
  const std::vector<replay::TransitionSample> real = {MakeSample(cfg, 1, false, false)};
  uint64_t updates = 0;
  while (!learner.done() && updates < 100) {
    learner.Train(real, {}, 500);  // the replay holds more than the budget: updates decide
    ++updates;
  }
  EXPECT_EQ(updates, 12u);  // 3 x (104 - 100)
}

}  // namespace
}  // namespace socnav::learner
