// The paper report over harness runs written by hand: Table II's mean ± std over seeds beside
// the paper's rows, Fig. 6's points averaged over seeds at equal update counts, the files, and
// a bad table named.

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
// arriving time) and curve rows "updates,env_steps,scenario,mean_return".
void WriteRun(const fs::path& root, const std::string& method, int seed,
              const std::vector<std::tuple<std::string, double, double>>& table,
              const std::vector<std::tuple<int, int, std::string, double>>& curve) {
  const fs::path run = root / method / ("seed-" + std::to_string(seed));
  fs::create_directories(run / "final");
  fs::create_directories(run / "eval");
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

TEST(PaperReport, Fig6AlignsTheSeedsEvaluationsByTheirOrder) {
  const fs::path root = test_support::FreshDir("learner", "paper_report_order");
  // Two seeds evaluated at the same env steps after slightly different update counts; seed 2's
  // last evaluation is repeated (a resumed run) and counts once.
  WriteRun(root, "fdmca", 1, {{"passing", 0, 0}},
           {{3, 1000, "passing", 1}, {52, 2000, "passing", 3}});
  WriteRun(root, "fdmca", 2, {{"passing", 0, 0}},
           {{5, 1000, "passing", 2}, {49, 2000, "passing", 5}, {49, 2000, "passing", 5}});
  const std::vector<RewardPoint> points = AverageRewardCurves(ReadPaperRuns(root.string()).runs);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].seeds, 2u);
  EXPECT_DOUBLE_EQ(points[0].updates, 4.0);
  EXPECT_DOUBLE_EQ(points[0].mean_reward, 1.5);
  EXPECT_EQ(points[1].evaluation, 2u);
  EXPECT_EQ(points[1].seeds, 2u);
  EXPECT_DOUBLE_EQ(points[1].env_steps, 2000.0);
  EXPECT_DOUBLE_EQ(points[1].mean_reward, 4.0);
}

TEST(PaperReport, Fig6AveragesTheMeanReturnOverScenariosThenSeeds) {
  const std::vector<RewardPoint> points =
      AverageRewardCurves(ReadPaperRuns(ThreeRuns().string()).runs);
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(points[0].method, "ours");
  EXPECT_EQ(points[0].evaluation, 1u);
  EXPECT_DOUBLE_EQ(points[0].updates, 100.0);
  EXPECT_DOUBLE_EQ(points[0].env_steps, 1050.0);
  EXPECT_DOUBLE_EQ(points[0].mean_reward, 3.0);  // seed 1: (1 + 3) / 2, seed 2: 4
  EXPECT_NEAR(points[0].std_reward, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(points[0].seeds, 2u);
  EXPECT_DOUBLE_EQ(points[1].mean_reward, 8.0);
  EXPECT_EQ(points[2].method, "mnds");
  EXPECT_DOUBLE_EQ(points[2].std_reward, 0.0);
  EXPECT_THAT(FormatRewardCsv(points),
              HasSubstr("method,evaluation,updates,env_steps,mean_reward,std_reward,seeds\n"
                        "ours,1,100,1050,3,1.41421,2\n"));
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
