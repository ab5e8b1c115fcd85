#include "sim/metrics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace socnav::sim {
namespace {

using ::testing::HasSubstr;

StepMetrics Step(double x, double y, double v, double laser, double dynamic, double separation) {
  StepMetrics s;
  s.pose = {x, y, 0.0};
  s.velocity = {v, 0.0};
  s.min_laser_m = laser;
  s.nearest_dynamic_m = dynamic;
  s.min_separation_m = separation;
  return s;
}

// Safety 0.5 m and comfort 1.0 m (the defaults), dt = 0.1 s, starting at the origin.
EpisodeRecorder ScriptedEpisode() {
  EpisodeRecorder rec(config::MetricsConfig(), 0.1, {0.0, 0.0, 0.0});
  rec.Add(Step(0.3, 0.4, 0.1, 1.0, 2.0, 1.5));  // 0.5 m moved; safe; comfortable
  rec.Add(Step(0.3, 1.4, 0.3, 0.4, 0.8, 0.9));  // 1.0 m; too near an obstacle and a person
  rec.Add(Step(1.3, 1.4, 0.4, 0.6, 1.0, 0.7));  // 1.0 m; safe; comfortable (at the threshold)
  rec.Add(Step(1.3, 1.4, 0.4, 0.5, 0.2, 2.0));  // 0 m; safe (at the threshold); too near
  return rec;
}

TEST(Metrics, ScriptedEpisode) {
  const EpisodeMetrics m = ScriptedEpisode().Finish("towards", AgentStatus::kArrived);
  EXPECT_EQ(m.scenario, "towards");
  EXPECT_TRUE(m.success);
  EXPECT_FALSE(m.collision);
  EXPECT_FALSE(m.timeout);
  EXPECT_EQ(m.steps, 4u);
  EXPECT_NEAR(m.time_s, 0.4, 1e-12);
  EXPECT_NEAR(m.path_length_m, 2.5, 1e-12);
  EXPECT_DOUBLE_EQ(m.ego_score, 75.0);     // 3 of 4 steps with laser >= 0.5
  EXPECT_DOUBLE_EQ(m.social_score, 50.0);  // 2 of 4 steps with nobody within 1.0
  EXPECT_DOUBLE_EQ(m.min_separation_m, 0.7);
  // |0.4 − 2·0.3 + 0.1| = 0.1 and |0.4 − 2·0.4 + 0.3| = 0.1, over dt² = 0.01: mean 10 m/s³.
  EXPECT_NEAR(m.jerk, 10.0, 1e-9);
}

TEST(Metrics, StatusDecidesTheOutcome) {
  const EpisodeRecorder rec = ScriptedEpisode();
  const EpisodeMetrics hit = rec.Finish("x", AgentStatus::kCollided);
  EXPECT_FALSE(hit.success);
  EXPECT_TRUE(hit.collision);
  EXPECT_FALSE(hit.timeout);
  const EpisodeMetrics slow = rec.Finish("x", AgentStatus::kTimedOut);
  EXPECT_TRUE(slow.timeout);
  EXPECT_FALSE(slow.success);
  const EpisodeMetrics cut = rec.Finish("x", AgentStatus::kRunning);
  EXPECT_TRUE(cut.timeout);
  EXPECT_FALSE(cut.success);
  EXPECT_FALSE(cut.collision);
  EXPECT_FALSE(hit.pedestrian_collision);
  const EpisodeMetrics person = rec.Finish("x", AgentStatus::kCollided, true);
  EXPECT_TRUE(person.collision);
  EXPECT_TRUE(person.pedestrian_collision);
  EXPECT_FALSE(rec.Finish("x", AgentStatus::kArrived, true).pedestrian_collision);
}

TEST(Metrics, JerkNeedsThreeVelocities) {
  EpisodeRecorder rec(config::MetricsConfig(), 0.1, {1.0, 1.0, 0.0});
  rec.Add(Step(1.0, 1.0, 0.0, 1.0, 2.0, 3.0));
  rec.Add(Step(1.0, 1.0, 0.5, 1.0, 2.0, 3.0));
  const EpisodeMetrics m = rec.Finish("x", AgentStatus::kCollided);
  EXPECT_DOUBLE_EQ(m.jerk, 0.0);
  EXPECT_DOUBLE_EQ(m.path_length_m, 0.0);
  EXPECT_NEAR(m.time_s, 0.2, 1e-12);
}

TEST(Metrics, ThresholdsComeFromTheConfig) {
  config::MetricsConfig cfg;
  cfg.set_safety_distance_m(0.45);
  cfg.set_comfort_distance_m(0.5);
  EpisodeRecorder rec(cfg, 0.1, {0.0, 0.0, 0.0});
  rec.Add(Step(0.0, 0.0, 0.0, 0.4, 0.6, 1.0));
  rec.Add(Step(0.0, 0.0, 0.0, 0.5, 0.5, 1.0));
  const EpisodeMetrics m = rec.Finish("x", AgentStatus::kArrived);
  EXPECT_DOUBLE_EQ(m.ego_score, 50.0);
  EXPECT_DOUBLE_EQ(m.social_score, 100.0);
}

EpisodeMetrics Episode(const std::string& scenario, AgentStatus status, double time, double path,
                       double ego, double social, double separation, double jerk) {
  EpisodeMetrics e;
  e.scenario = scenario;
  e.success = status == AgentStatus::kArrived;
  e.collision = status == AgentStatus::kCollided;
  e.timeout = status == AgentStatus::kTimedOut;
  e.time_s = time;
  e.path_length_m = path;
  e.ego_score = ego;
  e.social_score = social;
  e.min_separation_m = separation;
  e.jerk = jerk;
  return e;
}

// The crossing collision is one with a pedestrian.
std::vector<EpisodeMetrics> Mix() {
  std::vector<EpisodeMetrics> mix = {
      Episode("towards", AgentStatus::kArrived, 10.0, 8.0, 90.0, 80.0, 0.5, 2.0),
      Episode("towards", AgentStatus::kCollided, 5.0, 3.0, 70.0, 60.0, 0.0, 4.0),
      Episode("crossing", AgentStatus::kCollided, 3.0, 2.0, 50.0, 40.0, 0.1, 1.0),
      Episode("towards", AgentStatus::kTimedOut, 40.0, 6.0, 100.0, 100.0, 1.0, 0.0),
      Episode("crossing", AgentStatus::kTimedOut, 40.0, 1.0, 100.0, 90.0, 0.3, 3.0),
  };
  mix[2].pedestrian_collision = true;
  return mix;
}

TEST(Metrics, SummarizeAveragesPerScenario) {
  const std::vector<ScenarioSummary> rows = Summarize(Mix());
  ASSERT_EQ(rows.size(), 2u);
  const ScenarioSummary& c = rows[0];  // name order
  const ScenarioSummary& t = rows[1];
  EXPECT_EQ(c.scenario, "crossing");
  EXPECT_EQ(t.scenario, "towards");

  EXPECT_EQ(t.episodes, 3u);
  EXPECT_NEAR(t.success_rate, 100.0 / 3.0, 1e-9);
  EXPECT_NEAR(t.collision_rate, 100.0 / 3.0, 1e-9);
  EXPECT_NEAR(t.timeout_rate, 100.0 / 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(t.arriving_time_s, 10.0);  // the successful episode only
  EXPECT_DOUBLE_EQ(t.path_length_m, 8.0);
  EXPECT_NEAR(t.ego_score, 260.0 / 3.0, 1e-9);  // all episodes
  EXPECT_NEAR(t.social_score, 80.0, 1e-9);
  EXPECT_DOUBLE_EQ(t.min_separation_m, 0.0);
  EXPECT_NEAR(t.jerk, 2.0, 1e-9);
  EXPECT_DOUBLE_EQ(t.pedestrian_collision_rate, 0.0);

  EXPECT_EQ(c.episodes, 2u);
  EXPECT_DOUBLE_EQ(c.success_rate, 0.0);
  EXPECT_DOUBLE_EQ(c.collision_rate, 50.0);
  EXPECT_DOUBLE_EQ(c.timeout_rate, 50.0);
  EXPECT_TRUE(std::isnan(c.arriving_time_s));
  EXPECT_TRUE(std::isnan(c.path_length_m));
  EXPECT_DOUBLE_EQ(c.ego_score, 75.0);
  EXPECT_DOUBLE_EQ(c.social_score, 65.0);
  EXPECT_DOUBLE_EQ(c.min_separation_m, 0.1);
  EXPECT_DOUBLE_EQ(c.jerk, 2.0);
  EXPECT_DOUBLE_EQ(c.pedestrian_collision_rate, 50.0);  // counted in collision_rate too

  EXPECT_TRUE(Summarize({}).empty());
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(Metrics, TablePrintsThresholdsAndRows) {
  config::MetricsConfig cfg;
  cfg.set_safety_distance_m(0.35);
  cfg.set_comfort_distance_m(1.2);
  const std::string table = FormatTable(Summarize(Mix()), cfg);
  EXPECT_THAT(table, HasSubstr("safety distance 0.35 m"));
  EXPECT_THAT(table, HasSubstr("comfort distance 1.20 m"));
  EXPECT_THAT(table, HasSubstr("Jerk: mean |v_t - 2 v_(t-1) + v_(t-2)| / dt^2"));
  const std::vector<std::string> lines = Lines(table);
  ASSERT_EQ(lines.size(), 6u);  // 3 notes, header, 2 rows
  EXPECT_EQ(lines[3].rfind("scenario", 0), 0u);
  EXPECT_EQ(lines[4].rfind("crossing", 0), 0u);
  EXPECT_EQ(lines[5].rfind("towards", 0), 0u);
  // Fixed width: header and rows line up.
  EXPECT_EQ(lines[4].size(), lines[3].size());
  EXPECT_EQ(lines[5].size(), lines[3].size());
  // No successful crossing episode: arriving time and path length print as "-".
  EXPECT_THAT(lines[4], HasSubstr(" - "));
  EXPECT_THAT(lines[4], ::testing::Not(HasSubstr("nan")));
  EXPECT_THAT(lines[5], HasSubstr("33.3"));
  EXPECT_THAT(lines[5], HasSubstr("10.00"));
}

TEST(Metrics, CsvHasHeaderAndOneRowPerScenario) {
  const std::vector<std::string> lines = Lines(FormatCsv(Summarize(Mix())));
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0],
            "scenario,episodes,success_rate,collision_rate,timeout_rate,arriving_time_s,ego_score,"
            "social_score,path_length_m,min_separation_m,jerk,pedestrian_collision_rate");
  EXPECT_EQ(lines[1], "crossing,2,0,50,50,,75,65,,0.1,2,50");
  EXPECT_EQ(lines[2].rfind("towards,3,33.33", 0), 0u);
  EXPECT_THAT(lines[2], HasSubstr(",10,"));
}

TEST(Metrics, CsvParsesBackWithNoValueAsNaN) {
  const std::vector<ScenarioSummary> rows = ParseCsv(FormatCsv(Summarize(Mix())), "table.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].scenario, "crossing");
  EXPECT_EQ(rows[0].episodes, 2u);
  EXPECT_DOUBLE_EQ(rows[0].collision_rate, 50.0);
  EXPECT_TRUE(std::isnan(rows[0].arriving_time_s));
  EXPECT_DOUBLE_EQ(rows[0].jerk, 2.0);
  EXPECT_NEAR(rows[1].success_rate, 100.0 / 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(rows[1].arriving_time_s, 10.0);
  EXPECT_DOUBLE_EQ(rows[0].pedestrian_collision_rate, 50.0);
  EXPECT_DOUBLE_EQ(rows[1].pedestrian_collision_rate, 0.0);
}

TEST(Metrics, CsvFromBeforePedestriansParsesWithNoPedestrianValue) {
  const std::vector<ScenarioSummary> rows = ParseCsv(
      "scenario,episodes,success_rate,collision_rate,timeout_rate,arriving_time_s,ego_score,"
      "social_score,path_length_m,min_separation_m,jerk\n"
      "passing,4,75,25,0,9.5,90,80,8.1,0.2,1.5\n",
      "old.csv");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_DOUBLE_EQ(rows[0].collision_rate, 25.0);
  EXPECT_DOUBLE_EQ(rows[0].jerk, 1.5);
  EXPECT_TRUE(std::isnan(rows[0].pedestrian_collision_rate));
  EXPECT_THROW(ParseCsv("scenario,episodes,success_rate,collision_rate,timeout_rate,"
                        "arriving_time_s,ego_score,social_score,path_length_m,min_separation_m,"
                        "jerk\npassing,4,75,25,0,9.5,90,80,8.1,0.2,1.5,0\n",
                        "old.csv"),
               std::runtime_error);
}

TEST(Metrics, CsvThatIsNotATableIsNamedWithItsLine) {
  const auto error_of = [](const std::string& text) {
    try {
      ParseCsv(text, "run/table.csv");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error_of("a,b\n"), HasSubstr("run/table.csv:1: not a results table"));
  const std::string header = Lines(FormatCsv({}))[0] + "\n";
  EXPECT_THAT(error_of(header + "passing,2,50\n"), HasSubstr("run/table.csv:2: not a results row"));
  EXPECT_THAT(error_of(header + "passing,2,5x,0,0,,,,,,,\n"), HasSubstr("run/table.csv:2:"));
  EXPECT_THAT(error_of(header + "passing,-1,0,0,0,,,,,,,\n"), HasSubstr("run/table.csv:2:"));
  EXPECT_EQ(error_of(header + "passing,2,0,0,100,,,,,,,\n"), "no error");
}

TEST(Metrics, MarkdownIsTableIIOrderWithDashesForNoValue) {
  const std::vector<std::string> lines = Lines(FormatMarkdown(Summarize(Mix())));
  ASSERT_EQ(lines.size(), 4u);  // header, rule, crossing, towards
  EXPECT_EQ(lines[0].rfind("| scenario | runs | success % | arriving time (s) | ego score | "
                           "social score | collision % |",
                           0),
            0u);
  // crossing: no success, so no arriving time or path length.
  EXPECT_EQ(lines[2],
            "| crossing | 2 | 0.0 | - | 75.0 | 65.0 | 50.0 | 50.0 | - | 0.10 | 2.00 | 50.0 |");
  EXPECT_EQ(lines[3].rfind("| towards | 3 | 33.3 | 10.00 |", 0), 0u);
}

TEST(Metrics, AloneInTheArenaHasNoSeparation) {
  // A lone agent never measures a separation: the table shows "-", the CSV an empty field.
  const std::vector<ScenarioSummary> rows =
      Summarize({Episode("random", AgentStatus::kArrived, 9.0, 7.5, 100.0, 100.0, 1e9, 0.5)});
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_DOUBLE_EQ(rows[0].min_separation_m, 1e9);
  const std::vector<std::string> table = Lines(FormatTable(rows, config::MetricsConfig()));
  EXPECT_THAT(table.back(), HasSubstr(" - "));
  EXPECT_THAT(table.back(), ::testing::Not(HasSubstr("1000000000")));
  EXPECT_EQ(Lines(FormatCsv(rows))[1], "random,1,100,0,0,9,100,100,7.5,,0.5,0");
}

}  // namespace
}  // namespace socnav::sim
