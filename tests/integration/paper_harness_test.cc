// bench/paper/run_all.sh over the built binaries (SOCNAV_BUILD_DIR) on domain 67, with the smoke
// world, small networks and a budget of 80 stored env steps (40 after the warm-up): every method
// trains until its learner finishes (launch.sh then stops the cluster), its final checkpoint is
// evaluated, socnav-predict writes Table I from the "ours" replay log and socnav-paper-report
// Table II, Fig. 6 (CSV and PNG) and the provenance. A second call skips the finished run and
// adds a seed, which the report averages; a third, stopped by a method that cannot launch, still
// records itself in the provenance.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "tests/integration/process_util.h"
#include "tests/support/cluster_config.h"
#include "tests/support/read_file.h"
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

// Runs the harness with METHODS and SEEDS; its exit code (-1 when it outlived `timeout`).
int RunHarness(const fs::path& dir, const std::string& config, const std::string& methods,
               const std::string& seeds, std::chrono::nanoseconds timeout) {
  ChildProcess harness(
      {"/usr/bin/env", "CONFIG=" + config, "METHODS=" + methods, "SEEDS=" + seeds, "EVAL_ROUNDS=1",
       "ACTORS=1", "PREDICT_ARGS=--max-epochs 2 --max-sequences 200",
       "OUT=" + (dir / "out").string(), "DOMAIN=67", "GRACE_S=20", "bash",
       std::string(SOCNAV_SOURCE_DIR) + "/bench/paper/run_all.sh", SOCNAV_BUILD_DIR},
      (dir / "harness.out").string());
  const std::optional<int> status = harness.Wait(timeout);
  if (!status) {
    harness.Stop(SIGKILL, seconds(5));
    KillLeftovers(dir / "out");
    return -1;
  }
  return ExitCode(status);
}

TEST(PaperHarness, EveryMethodTrainsToItsBudgetAndTheTablesAndFiguresAreWritten) {
  const fs::path dir = FreshDir("integration", "paper_harness");
  const std::string config = (dir / "harness.textproto").string();
  std::ofstream(config) << test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR)
                        << "\n# socnav-overlay: the harness test's budget\n"
                        << "sim { time_limit_s: 2 }\n"  // episodes enough for Table I's split
                        << "mbpo { schedule: STRICT updates_per_step: 1 }\n"
                        // The warm-up (as STRICT needs), and actors held close to the learner.
                        << "replay { min_size_to_sample: 40 error_buffer: 8 }\n"
                        << "learner { max_env_steps: 80 eval_every_env_steps: 20 }\n";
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
  EXPECT_NE(ReadFile((out / "provenance.md").string()).find("- commit: "), std::string::npos);
  const std::string table1 = ReadFile((out / "table1.csv").string());
  EXPECT_NE(table1.find("step_1,step_2,step_3,step_4,step_5,mean"), std::string::npos) << table1;
  EXPECT_NE(table1.find("angle range"), std::string::npos) << table1;

  // Resumed: seed 1 is not trained again, seed 2 is, and Table II averages the two.
  ASSERT_EQ(RunHarness(dir, config, "ours", "1 2", budget.Left(seconds(120))), 0) << logs();
  EXPECT_NE(ReadFile((dir / "harness.out").string()).find("ours seed 1: done before (skipped"),
            std::string::npos);
  EXPECT_NE(ReadFile((out / "table2.md").string()).find("| Ours (this repo) | 2 |"),
            std::string::npos)
      << ReadFile((out / "table2.md").string());

  ASSERT_EQ(RunHarness(dir, config, "no-such-method", "1", budget.Left(seconds(60))), 1) << logs();
  const std::string provenance = ReadFile((out / "provenance.md").string());
  EXPECT_NE(provenance.find("METHODS=\"no-such-method\""), std::string::npos) << provenance;
  EXPECT_NE(provenance.find("- stopped with exit status 1 before the set was complete"),
            std::string::npos)
      << provenance;
}

}  // namespace
}  // namespace socnav::integration
