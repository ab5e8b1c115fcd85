// The monitor's aggregation, table and CSV rendering from hand-made Stats and EpisodeResults.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "monitor/csv_sink.h"
#include "monitor/from_wire.h"
#include "monitor/monitor_render.h"
#include "monitor/monitor_state.h"
#include "tests/support/scratch_dir.h"

namespace socnav::monitor {
namespace {

constexpr int64_t kSecond = 1000000000;

ProcessStats Actor(const std::string& name, double steps, int64_t t_ns) {
  return {
      name,
      "actor",
      t_ns,
      {{"steps_per_s", steps}, {"queue_pending", 3}, {"policy_version", 12}, {"policy_lag", 2}}};
}

EpisodeRecord Episode(const std::string& scenario, bool success, double time_s) {
  EpisodeRecord e;
  e.actor = 1;
  e.scenario = scenario;
  e.success = success;
  e.collision = !success;
  e.time_s = time_s;
  return e;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(MonitorState, KeepsTheLatestStatsPerProcess) {
  MonitorState state;
  state.Update(Actor("actor-1", 100, 1 * kSecond));
  state.Update(Actor("actor-2", 50, 1 * kSecond));
  state.Update(Actor("actor-1", 120, 2 * kSecond));
  ASSERT_EQ(state.processes().size(), 2u);
  EXPECT_EQ(state.processes().at("actor-1").Value("steps_per_s"), 120.0);
  EXPECT_EQ(state.processes().at("actor-1").Value("missing"), std::nullopt);
}

TEST(MonitorState, SuccessRatePerScenarioOverTheLastNEpisodes) {
  MonitorState state(4);
  state.AddEpisode(Episode("passing", false, 9.0));  // falls out of the window
  for (int i = 0; i < 3; ++i) state.AddEpisode(Episode("passing", true, 4.0 + i));
  state.AddEpisode(Episode("passing", false, 9.0));
  state.AddEpisode(Episode("crossing", true, 6.0));
  const std::vector<ScenarioSummary> s = state.Scenarios();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].scenario, "crossing");
  EXPECT_EQ(s[0].episodes, 1u);
  EXPECT_DOUBLE_EQ(s[0].success_rate, 1.0);
  EXPECT_EQ(s[1].scenario, "passing");
  EXPECT_EQ(s[1].episodes, 4u);
  EXPECT_DOUBLE_EQ(s[1].success_rate, 0.75);
  EXPECT_DOUBLE_EQ(s[1].collision_rate, 0.25);
  EXPECT_DOUBLE_EQ(s[1].mean_success_time_s, 5.0);
}

TEST(MonitorRender, OneRowPerProcessWithItsRestartsAndOneRowPerScenario) {
  MonitorState state(10);
  state.Update(Actor("actor-1", 1234.4, 9 * kSecond));
  state.Update(
      {"replay", "replay", 10 * kSecond, {{"inserts_per_s", 80.25}, {"samples_per_s", 32}}});
  state.Update({"learner",
                "learner",
                10 * kSecond,
                {{"updates_per_s", 24.5},
                 {"updates_per_env_step", 0.987},
                 {"policy_version", 7},
                 {"restarts", 2}}});
  state.AddEpisode(Episode("towards", true, 5.5));
  state.AddEpisode(Episode("towards", false, 2.0));
  const std::vector<std::string> lines = Lines(RenderTable(state, 10 * kSecond));
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[0].find("PROCESS"), 0u);
  EXPECT_EQ(lines[1],
            "actor-1          actor              1234          -          -          -        -  "
            "     12      2        -    1.0 up     pending=3");
  EXPECT_EQ(lines[2],
            "learner          learner               -          -          -       24.5     0.99  "
            "      7      -        2    0.0 up     -");
  EXPECT_EQ(lines[3],
            "replay           replay                -       80.2       32.0          -        -  "
            "      -      -        -    0.0 up     -");
  EXPECT_TRUE(lines[4].empty());
  EXPECT_EQ(lines[5].find("SCENARIO"), 0u);
  EXPECT_NE(lines[5].find("(last 10 episodes)"), std::string::npos);
  EXPECT_EQ(lines[6], "towards                 2      50.0       50.0       0.0       5.50");
}

TEST(MonitorRender, AProcessSilentForMoreThanTwoSecondsIsStaleAndItsAgeIsListed) {
  MonitorState state(10);
  state.Update(Actor("actor-1", 10.0, 7 * kSecond));
  state.Update({"learner", "learner", 9 * kSecond, {}});
  const std::vector<std::string> lines = Lines(RenderTable(state, 10 * kSecond));
  ASSERT_GE(lines.size(), 3u);
  EXPECT_NE(lines[0].find("AGE_S STATE"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("    3.0 STALE  "), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("    1.0 up     "), std::string::npos) << lines[2];
  EXPECT_EQ(RenderLiveness(state, 10 * kSecond), "# process age_s\nactor-1 3.0\nlearner 1.0\n");
}

TEST(MonitorCsv, StatsRowsAndEpisodeRowsWithQuoting) {
  const ProcessStats s{"actor,1", "actor", 1500000000, {{"steps_per_s", 12.5}, {"x\"y", 1}}};
  EXPECT_EQ(StatsCsvRows(s),
            "1.500,\"actor,1\",actor,steps_per_s,12.5\n"
            "1.500,\"actor,1\",actor,\"x\"\"y\",1\n");
  EpisodeRecord e = Episode("random", true, 7.25);
  e.episode = 42;
  e.policy_version = 3;
  e.ego_score = 99.5;
  EXPECT_EQ(EpisodeCsvRow(e, 2 * kSecond), "2.000,1,0,0,42,random,1,0,0,7.25,99.5,0,0,0,0,0,3\n");
}

TEST(MonitorCsv, SinkWritesHeadersOnceAndAppends) {
  const std::string dir = test_support::ClearedDir("monitor", "csv");
  for (int run = 0; run < 2; ++run) {
    CsvSink sink(dir);
    sink.Write({"replay", "replay", kSecond, {{"env_items", 5}}});
    sink.Write(Episode("passing", false, 1.0), kSecond);
    sink.Flush();
  }
  EXPECT_EQ(ReadFile(dir + "/monitor.csv"), std::string(kStatsCsvHeader) +
                                                "1.000,replay,replay,env_items,5\n"
                                                "1.000,replay,replay,env_items,5\n");
  const std::vector<std::string> episodes = Lines(ReadFile(dir + "/episodes.csv"));
  ASSERT_EQ(episodes.size(), 3u);
  EXPECT_EQ(episodes[0] + "\n", kEpisodesCsvHeader);
}

TEST(MonitorCsv, LivenessIsReplacedWhole) {
  const std::string dir = test_support::ClearedDir("monitor", "liveness");
  const CsvSink sink(dir);
  EXPECT_TRUE(sink.ReplaceLiveness("# process age_s\nactor-0 0.5\n"));
  EXPECT_TRUE(sink.ReplaceLiveness("# process age_s\nactor-0 1.5\n"));
  EXPECT_EQ(ReadFile(dir + "/liveness"), "# process age_s\nactor-0 1.5\n");
  EXPECT_FALSE(std::filesystem::exists(dir + "/liveness.tmp"));
}

TEST(MonitorFromWire, CopiesStatsAndEpisodeResults) {
  wire::StatValue values[2] = {{const_cast<char*>("a"), 1.0}, {const_cast<char*>("b"), 2.0}};
  wire::Stats stats{};
  stats.process = const_cast<char*>("learner");
  stats.role = const_cast<char*>("learner");
  stats.timestamp_ns = 7;
  stats.values._length = 2;
  stats.values._buffer = values;
  const ProcessStats p = FromWire(stats);
  EXPECT_EQ(p.process, "learner");
  EXPECT_EQ(p.timestamp_ns, 7);
  ASSERT_EQ(p.values.size(), 2u);
  EXPECT_EQ(p.values[1].first, "b");

  wire::EpisodeResult r{};
  r.scenario = nullptr;
  r.success = true;
  r.time_s = 3.0;
  r.policy_version = 9;
  const EpisodeRecord e = FromWire(r);
  EXPECT_EQ(e.scenario, "");
  EXPECT_TRUE(e.success);
  EXPECT_EQ(e.policy_version, 9u);
}

}  // namespace
}  // namespace socnav::monitor
