// The paper report over harness runs written by hand: Table II's mean ± std over seeds beside
// the paper's rows; Fig. 6's points at fixed env-step marks, averaged over seeds, unshifted by a
// stopped and resumed run's extra evaluations, a point short of seeds saying so, and each
// method's final value at its seeds' last common mark; the files; bad runs named.

#include "learner/paper_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "tests/support/scratch_dir.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Writes run <root>/<method>/seed-<seed> with one final-table row per scenario (success %,
// arriving time), curve rows "updates,env_steps,scenario,mean_return" and a config evaluating
// every `eval_every_env_steps` stored env steps.
void WriteRun(const fs::path& root, const std::string& method, int seed,
              const std::vector<std::tuple<std::string, double, double>>& table,
              const std::vector<std::tuple<int, int, std::string, double>>& curve,
              int eval_every_env_steps = 1000) {
  const fs::path run = root / method / ("seed-" + std::to_string(seed));
  fs::create_directories(run / "final");
  fs::create_directories(run / "eval");
  std::ofstream(run / "config.textproto")
      << "learner { eval_every_env_steps: " << eval_every_env_steps << " }\n";
  std::vector<sim::ScenarioSummary> rows;
  for (const auto& [scenario, success, time] : table) {
    sim::ScenarioSummary r;
    r.scenario = scenario;
    r.episodes = 20;
    r.success_rate = success;
    r.arriving_time_s = time;
    r.ego_score = 90;
    r.social_score = 80;
    rows.push_back(r);
  }
  std::ofstream(run / "final" / "table.csv") << sim::FormatCsv(rows);
  std::ofstream out(run / "eval" / "curve.csv");
  out << "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return,"
         "env_steps\n";
  for (const auto& [updates, env, scenario, ret] : curve) {
    out << updates << "," << scenario << ",4,50,25,25," << ret << "," << env << "\n";
  }
}

fs::path ThreeRuns() {
  const fs::path root = test_support::FreshDir("learner", "paper_report");
  WriteRun(root, "mnds", 1, {{"passing", 40, 20}}, {{100, 1000, "passing", -5}});
  WriteRun(root, "ours", 2, {{"passing", 100, 18}, {"crossing", 50, 16}},
           {{100, 1100, "passing", 4}, {100, 1100, "crossing", 4}, {200, 2100, "passing", 9}});
  WriteRun(root, "ours", 1, {{"passing", 50, 20}, {"crossing", 50, 14}},
           {{100, 1000, "passing", 1}, {100, 1000, "crossing", 3}, {200, 2000, "passing", 7}});
  fs::create_directories(root / "fdmca" / "seed-1" / "checkpoints");  // still training
  return root;
}

TEST(PaperReport, RunsAreReadInPaperOrderAndUnfinishedOnesListed) {
  const fs::path root = ThreeRuns();
  const PaperRuns found = ReadPaperRuns(root.string());
  ASSERT_EQ(found.runs.size(), 3u);
  EXPECT_EQ(found.runs[0].method, "ours");
  EXPECT_EQ(found.runs[0].seed, 1u);
  EXPECT_EQ(found.runs[1].seed, 2u);
  EXPECT_EQ(found.runs[2].method, "mnds");
  ASSERT_EQ(found.unfinished.size(), 1u);
  EXPECT_THAT(found.unfinished[0], HasSubstr("fdmca/seed-1"));
}

TEST(PaperReport, TableIIHasMeanAndStdOverSeedsBesideThePapersRows) {
  const std::string md = FormatTable2(ReadPaperRuns(ThreeRuns().string()).runs);
  // Passing: success 50 and 100 -> 75.0 ± 35.4, arriving time 20 and 18 -> 19.0 ± 1.4.
  EXPECT_THAT(md, HasSubstr("| Ours (this repo) | 2 | 75.0 ± 35.4 | 19.0 ± 1.4 | 90.0 ± 0.0 |"));
  // One seed: the value alone; a scenario the runs lack: dashes.
  EXPECT_THAT(md,
              HasSubstr("| MNDS (this repo) | 1 | 40.0 | 20.0 | 90.0 | 80.0 | - | - | - | - |"));
  EXPECT_THAT(md, HasSubstr("| OURS (paper) | - | 100 | 18.1 | 100 | 100 | 100 | 16.5 |"));
  EXPECT_THAT(md, HasSubstr("| FDMCA (paper) | - | 100 | 17.6 | 97 | 95 |"));
  EXPECT_LT(md.find("Ours (this repo)"), md.find("MNDS (this repo)"));
}

TEST(PaperReport, ReadsEachRunsEvaluationInterval) {
  const PaperRuns found = ReadPaperRuns(ThreeRuns().string());
  ASSERT_EQ(found.runs.size(), 3u);
  EXPECT_EQ(found.runs[0].eval_every_env_steps, 1000u);
}

// One evaluation of one scenario: updates, env steps and mean return.
using Evaluation = std::tuple<int, int, std::string, double>;

TEST(PaperReport, Fig6LinesSeedsUpByEnvStepsWhateverEvaluationsAStopAndResumeAdd) {
  const fs::path root = test_support::FreshDir("learner", "paper_report_resumed");
  // Seed 1 ran through: one evaluation a few env steps past each multiple of 1000, then the
  // final one after the last update, at the same env steps as the one at 5000.
  WriteRun(root, "ours-wo-20", 1, {{"passing", 0, 0}},
           {{1, 1003, "passing", -30},
            {20000, 2005, "passing", -20},
            {40000, 3002, "passing", -10},
            {60000, 4004, "passing", -6},
            {79900, 5010, "passing", -2},
            {80000, 5010, "passing", 9}});
  // Seed 2 was stopped at 2600 env steps (its last evaluation then), resumed, and evaluated
  // again on the resume; the outliers would show in any point they were mixed into.
  WriteRun(root, "ours-wo-20", 2, {{"passing", 0, 0}},
           {{1, 1002, "passing", -26},
            {19800, 2001, "passing", -16},
            {31000, 2600, "passing", 100},
            {31005, 2603, "passing", 200},
            {39900, 3004, "passing", -6},
            {59800, 4001, "passing", -2},
            {79950, 5019, "passing", 2},
            {80000, 5019, "passing", 7}});
  const std::vector<RewardPoint> points = AverageRewardCurves(ReadPaperRuns(root.string()).runs);
  ASSERT_EQ(points.size(), 5u);
  const double expected[] = {-28, -18, -8, -4, 0};
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(points[i].env_steps, 1000u * (i + 1)) << i;
    EXPECT_EQ(points[i].seeds, 2u) << i;
    EXPECT_EQ(points[i].method_seeds, 2u) << i;
    EXPECT_DOUBLE_EQ(points[i].mean_reward, expected[i]) << i;
    EXPECT_DOUBLE_EQ(points[i].std_reward, std::sqrt(8.0)) << i;  // the seeds 4 apart
  }
  EXPECT_DOUBLE_EQ(points[2].updates, 39950.0);
  const std::vector<RewardPoint> finals = FinalRewards(points);
  ASSERT_EQ(finals.size(), 1u);
  EXPECT_EQ(finals[0].env_steps, 5000u);
  EXPECT_DOUBLE_EQ(finals[0].mean_reward, 0.0);
  EXPECT_THAT(FormatFinalRewards(finals),
              HasSubstr("| method | env steps | seeds | average reward |\n|---|---|---|---|\n"
                        "| Ours w/o-20 | 5000 | 2 | 0.0 ± 2.8 |\n"));
}

TEST(PaperReport, APointShortOfSeedsSaysSoAndTheFinalValueIsTheLastCommonOne) {
  const fs::path root = test_support::FreshDir("learner", "paper_report_short");
  WriteRun(root, "mnds", 1, {{"passing", 0, 0}},
           {{1, 1001, "passing", -20}, {40, 2001, "passing", -10}, {80, 3001, "passing", 4}});
  // Seed 2 missed the mark at 2000 (nothing between 2000 and 3000) and ran shorter.
  WriteRun(root, "mnds", 2, {{"passing", 0, 0}},
           {{1, 1002, "passing", -30}, {40, 3002, "passing", -2}});
  WriteRun(root, "mnds", 3, {{"passing", 0, 0}},
           {{1, 1003, "passing", -25}, {40, 2003, "passing", -12}});
  const std::vector<RewardPoint> points = AverageRewardCurves(ReadPaperRuns(root.string()).runs);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].seeds, 3u);
  EXPECT_EQ(points[1].env_steps, 2000u);
  EXPECT_EQ(points[1].seeds, 2u);
  EXPECT_EQ(points[1].method_seeds, 3u);
  EXPECT_DOUBLE_EQ(points[1].mean_reward, -11.0);
  EXPECT_EQ(points[2].seeds, 2u);
  EXPECT_THAT(FormatRewardCsv(points), HasSubstr("\nmnds,2000,2,3,40,-11,1.41421\n"));
  const std::vector<RewardPoint> finals = FinalRewards(points);
  ASSERT_EQ(finals.size(), 1u);
  EXPECT_EQ(finals[0].env_steps, 1000u);
  EXPECT_DOUBLE_EQ(finals[0].mean_reward, -25.0);
}

TEST(PaperReport, Fig6AveragesTheMeanReturnOverScenariosThenSeeds) {
  const std::vector<RewardPoint> points =
      AverageRewardCurves(ReadPaperRuns(ThreeRuns().string()).runs);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].method, "ours");
  EXPECT_EQ(points[0].env_steps, 1000u);
  EXPECT_DOUBLE_EQ(points[0].updates, 100.0);
  EXPECT_DOUBLE_EQ(points[0].mean_reward, 3.0);  // seed 1: (1 + 3) / 2, seed 2: 4
  EXPECT_NEAR(points[0].std_reward, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(points[0].seeds, 2u);
  EXPECT_DOUBLE_EQ(points[1].mean_reward, 8.0);
  EXPECT_EQ(points[2].method, "mnds");
  EXPECT_DOUBLE_EQ(points[2].std_reward, 0.0);
  EXPECT_THAT(FormatRewardCsv(points),
              HasSubstr("method,env_steps,seeds,method_seeds,updates,mean_reward,std_reward\n"
                        "ours,1000,2,2,100,3,1.41421\n"));
}

TEST(PaperReport, ARunWhoseEvaluationsHaveNoMarksIsNamed) {
  const fs::path root = test_support::FreshDir("learner", "paper_report_unmarked");
  WriteRun(root, "fdmca", 4, {{"passing", 0, 0}}, {{1, 1001, "passing", -20}}, 0);
  EXPECT_THAT([&] { AverageRewardCurves(ReadPaperRuns(root.string()).runs); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("fdmca seed 4: its config.textproto sets no "
                            "learner.eval_every_env_steps")));
  WriteRun(root, "fdmca", 4, {{"passing", 0, 0}}, {{1, 1001, "passing", -20}});
  std::ofstream(root / "fdmca" / "seed-4" / "eval" / "curve.csv")
      << "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return\n"
         "1,passing,4,50,25,25,-20\n";
  EXPECT_THAT([&] { AverageRewardCurves(ReadPaperRuns(root.string()).runs); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("fdmca seed 4: eval/curve.csv has rows without env_steps")));
}

TEST(PaperReport, WritesTheTableTheCurveAndTheFigure) {
  const fs::path root = ThreeRuns();
  const fs::path out = root / "report";
  const std::vector<std::string> files = WritePaperReport(root.string(), out.string());
  ASSERT_EQ(files.size(), 3u);
  for (const std::string& f : files) EXPECT_GT(fs::file_size(f), 0u) << f;
  const cv::Mat png = cv::imread((out / "fig6.png").string());
  EXPECT_EQ(png.cols, 700);
  EXPECT_EQ(png.rows, 450);
  std::ifstream table(out / "table2.md");
  const std::string md((std::istreambuf_iterator<char>(table)), std::istreambuf_iterator<char>());
  EXPECT_THAT(md, HasSubstr("Not finished yet"));
  // Ours' seeds share the marks 1000 and 2000: its final value is at 2000, (7 + 9) / 2.
  EXPECT_THAT(md, HasSubstr("| Ours | 2000 | 2 | 8.0 ± 1.4 |"));
}

TEST(PaperReport, ABadTableIsNamedAndNothingIsWritten) {
  const fs::path root = ThreeRuns();
  std::ofstream(root / "ours" / "seed-2" / "final" / "table.csv") << "not a table\n";
  try {
    WritePaperReport(root.string(), (root / "report").string());
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("ours/seed-2/final/table.csv:1:"));
  }
  EXPECT_FALSE(fs::exists(root / "report"));
  EXPECT_THROW(WritePaperReport((root / "missing").string(), root.string()), std::runtime_error);
}

}  // namespace
}  // namespace socnav::learner
