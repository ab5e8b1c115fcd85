// bench/paper/run_all.sh, as the docs' `CONFIG=<preset> bench/paper/run_all.sh`, over the built
// binaries (SOCNAV_BUILD_DIR) on domain 67, with the smoke world, small networks and a budget of
// 80 stored env steps (40 after the warm-up), evaluated every 20: a preset without a budget and
// an unknown method are refused before anything runs; every method trains until its learner
// finishes (launch.sh then stops the cluster), its final checkpoint is evaluated, socnav-predict
// writes Table I from the "ours" replay log and socnav-paper-report Table II, Fig. 6 (CSV and
// PNG), and the provenance names each binary's --version. A second call skips the finished run
// and adds a seed that stops part-way (at 50 env steps); a third continues it to the budget, and
// Fig. 6 still has both seeds at each mark. A fourth, stopped by a launch that fails, still
// records itself in the provenance.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/integration/process_util.h"
#include "tests/support/cluster_config.h"
#include "tests/support/read_file.h"
#include "tests/support/run_command.h"
#include "tests/support/wait_until.h"

namespace socnav::integration {
namespace {

namespace fs = std::filesystem;
using std::chrono::seconds;

const char* const kMethods[] = {"ours", "ours-wo-1", "ours-wo-20", "fdmca", "mnds"};

// SIGKILLs every process a run under `out` started that still runs (launch.sh's children,
// should the harness have been killed).
void KillLeftovers(const fs::path& out) {
  if (!fs::is_directory(out)) return;
  for (const auto& entry : fs::recursive_directory_iterator(out)) {
    if (entry.path().filename() != "pids") continue;
    std::ifstream in(entry.path());
    std::string name;
    pid_t pid = 0;
    while (in >> name >> pid) {
      if (Alive(pid)) kill(pid, SIGKILL);
    }
  }
}

const std::string kHarness = std::string(SOCNAV_SOURCE_DIR) + "/bench/paper/run_all.sh";

// Runs the harness with CONFIG, METHODS, SEEDS and then `domain`; its exit code (-1 when it
// outlived `timeout`).
int RunHarness(const fs::path& dir, const std::string& config, const std::string& methods,
               const std::string& seeds, std::chrono::nanoseconds timeout,
               const std::string& domain = "67") {
  ChildProcess harness(
      {"/usr/bin/env", "CONFIG=" + config, "METHODS=" + methods, "SEEDS=" + seeds, "EVAL_ROUNDS=1",
       "ACTORS=1", "PREDICT_ARGS=--max-epochs 2 --max-sequences 200",
       "OUT=" + (dir / "out").string(), "DOMAIN=" + domain, "GRACE_S=20", "bash", kHarness,
       SOCNAV_BUILD_DIR},
      (dir / "harness.out").string());
  const std::optional<int> status = harness.Wait(timeout);
  if (!status) {
    harness.Stop(SIGKILL, seconds(5));
    KillLeftovers(dir / "out");
    return -1;
  }
  return ExitCode(status);
}

// Writes the harness test's preset at `path`: the smoke cluster with a budget of `max_env_steps`.
void WritePreset(const std::string& path, int max_env_steps) {
  std::ofstream(path) << test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR)
                      << "\n# socnav-overlay: the harness test's budget\n"
                      << "sim { time_limit_s: 2 }\n"  // episodes enough for Table I's split
                      << "mbpo { schedule: STRICT updates_per_step: 1 }\n"
                      // The warm-up (as STRICT needs), and actors held close to the learner.
                      << "replay { min_size_to_sample: 40 error_buffer: 8 }\n"
                      << "learner { max_env_steps: " << max_env_steps
                      << " eval_every_env_steps: 20 }\n";
}

// The env_steps column of Fig. 6's CSV rows of `method`, and their seeds columns joined "n/of".
std::vector<std::pair<int, std::string>> Fig6Points(const std::string& csv,
                                                    const std::string& method) {
  std::vector<std::pair<int, std::string>> points;
  std::istringstream lines(csv);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind(method + ",", 0) != 0) continue;
    std::istringstream fields(line.substr(method.size() + 1));
    std::string env_steps, seeds, method_seeds;
    std::getline(fields, env_steps, ',');
    std::getline(fields, seeds, ',');
    std::getline(fields, method_seeds, ',');
    points.emplace_back(std::stoi(env_steps), seeds + "/" + method_seeds);
  }
  return points;
}

TEST(PaperHarness, EveryMethodTrainsToItsBudgetAndTheTablesAndFiguresAreWritten) {
  const fs::path dir = FreshDir("integration", "paper_harness");
  const std::string config = (dir / "harness.textproto").string();
  WritePreset(config, 80);
  const std::string harness_command =
      "OUT=" + (dir / "out").string() + " bash " + kHarness + " " + SOCNAV_BUILD_DIR;
  // Refused before anything runs: a preset without learner.max_env_steps, an unknown method.
  const auto [no_budget, no_budget_status] =
      test_support::RunCommand("CONFIG=" + std::string(SOCNAV_SOURCE_DIR) +
                               "/deploy/configs/smoke.textproto " + harness_command);
  EXPECT_EQ(ExitCode(no_budget_status), 2) << no_budget;
  EXPECT_NE(no_budget.find("smoke.textproto sets no learner.max_env_steps"), std::string::npos)
      << no_budget;
  const auto [unknown, unknown_status] =
      test_support::RunCommand("CONFIG=" + config + " METHODS=no-such-method " + harness_command);
  EXPECT_EQ(ExitCode(unknown_status), 2) << unknown;
  EXPECT_NE(unknown.find("unknown method 'no-such-method'"), std::string::npos) << unknown;
  EXPECT_FALSE(fs::exists(dir / "out"));

  std::string all;
  for (const char* m : kMethods) all += std::string(all.empty() ? "" : " ") + m;
  // What a failing assertion prints: the harness's output and every process's log.
  const auto logs = [&] {
    return ReadFile((dir / "harness.out").string()) + test_support::LogTails(dir / "out");
  };
  // The three runs take their time from this budget, so that a slow failure ends in an assertion
  // with the logs before ctest's 600 s timeout ends the test without them.
  const test_support::WaitBudget budget(seconds(540));
  ASSERT_EQ(RunHarness(dir, config, all, "1", budget.Left(seconds(420))), 0) << logs();

  const fs::path out = dir / "out";
  for (const char* method : kMethods) {
    const fs::path run = out / method / "seed-1";
    EXPECT_NE(ReadFile((run / "logs" / "launch.log").string())
                  .find("cluster stopped (the learner finished)"),
              std::string::npos)
        << method;
    EXPECT_NE(ReadFile((run / "final" / "table.csv").string()).find("\ncrossing,"),
              std::string::npos)
        << method;
    // Evaluated as the env steps grew (past multiples of 20) and at the end.
    const std::string curve = ReadFile((run / "eval" / "curve.csv").string());
    EXPECT_GE(std::count(curve.begin(), curve.end(), '\n'), 1 + 4 * 2) << method << "\n" << curve;
  }
  const std::string table = ReadFile((out / "table2.md").string());
  for (const char* row : {"| Ours (this repo) | 1 |", "| Ours w/o-1 (this repo) | 1 |",
                          "| Ours w/o-20 (this repo) | 1 |", "| FDMCA (this repo) | 1 |",
                          "| MNDS (this repo) | 1 |", "| OURS (paper) |"}) {
    EXPECT_NE(table.find(row), std::string::npos) << row << " missing from\n" << table;
  }
  const std::string fig6 = ReadFile((out / "fig6.csv").string());
  for (const char* method : kMethods) {
    EXPECT_NE(fig6.find(std::string("\n") + method + ","), std::string::npos) << fig6;
  }
  EXPECT_GT(fs::file_size(out / "fig6.png"), 1000u);
  // The provenance names the binaries' own versions: the commit and build each was made from.
  const std::string provenance_1 = ReadFile((out / "provenance.md").string());
  for (const char* tool : {"learner/socnav-learner", "modelserver/socnav-predict"}) {
    const auto [version, status] =
        test_support::RunCommand(std::string(SOCNAV_BUILD_DIR) + "/" + tool + " --version");
    ASSERT_EQ(ExitCode(status), 0) << version;
    EXPECT_NE(version.find(", commit "), std::string::npos) << version;
    EXPECT_NE(provenance_1.find("  - `" + version.substr(0, version.find('\n')) + "`\n"),
              std::string::npos)
        << tool << "\n"
        << provenance_1;
  }
  const std::string table1 = ReadFile((out / "table1.csv").string());
  EXPECT_NE(table1.find("step_1,step_2,step_3,step_4,step_5,mean"), std::string::npos) << table1;
  EXPECT_NE(table1.find("angle range"), std::string::npos) << table1;

  // Seed 1 is not trained again; seed 2 stops part-way, at 50 env steps (with a final
  // checkpoint and evaluation there, as a stopped run makes), then is continued to the budget.
  const std::string part_way = (dir / "part_way.textproto").string();
  WritePreset(part_way, 50);
  ASSERT_EQ(RunHarness(dir, part_way, "ours", "1 2", budget.Left(seconds(120))), 0) << logs();
  EXPECT_NE(ReadFile((dir / "harness.out").string()).find("ours seed 1: done before (skipped"),
            std::string::npos);
  fs::remove_all(out / "ours" / "seed-2" / "final");
  ASSERT_EQ(RunHarness(dir, config, "ours", "2", budget.Left(seconds(120))), 0) << logs();
  EXPECT_NE(ReadFile((out / "table2.md").string()).find("| Ours (this repo) | 2 |"),
            std::string::npos)
      << ReadFile((out / "table2.md").string());
  // Fig. 6's points are at the marks (multiples of 20) whatever evaluations the stop added, each
  // saying how many of the two seeds it has (seed 2 may skip a mark its actors passed while it
  // was stopped), and the final value is at the last mark both have (none without one).
  const std::string resumed_fig6 = ReadFile((out / "fig6.csv").string());
  const auto ours = Fig6Points(resumed_fig6, "ours");
  ASSERT_FALSE(ours.empty()) << resumed_fig6;
  std::optional<int> last_common;
  for (const auto& [env_steps, seeds] : ours) {
    EXPECT_EQ(env_steps % 20, 0) << resumed_fig6;
    EXPECT_TRUE(seeds == "1/2" || seeds == "2/2") << resumed_fig6;
    if (seeds == "2/2") last_common = env_steps;
  }
  const std::string table2 = ReadFile((out / "table2.md").string());
  const std::string final_row =
      last_common ? "| Ours | " + std::to_string(*last_common) + " | 2 |" : "| Ours | ";
  EXPECT_EQ(table2.find(final_row) != std::string::npos, last_common.has_value())
      << table2 << resumed_fig6;

  // A launch that fails (no DDS domain 233) stops the call, which provenance.md still records.
  ASSERT_EQ(RunHarness(dir, config, "ours", "3", budget.Left(seconds(60)), "233"), 1) << logs();
  const std::string provenance = ReadFile((out / "provenance.md").string());
  EXPECT_NE(provenance.find("SEEDS=\"3\""), std::string::npos) << provenance;
  EXPECT_NE(provenance.find("- stopped with exit status 1 before the set was complete"),
            std::string::npos)
      << provenance;
}

}  // namespace
}  // namespace socnav::integration
