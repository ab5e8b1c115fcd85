// A supervised smoke cluster (deploy/launch.sh --all, domain 69) loses actor-1, the model server,
// the learner, the replay and the robot to SIGKILL, one at a time. Each comes back (reporting
// restarts 1); the learner resumes and the model server reloads its ensemble; the learner's
// policy versions never go down, nor does any process's within one run of it; every batch an
// actor saw acknowledged is in the replay's log afterwards, counted by (actor, sequence); and the
// robot keeps ticking while the others die.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/integration/launch_util.h"
#include "tests/integration/process_util.h"
#include "tests/support/read_file.h"
#include "tests/support/stored_batches.h"
#include "tests/support/wait_until.h"

namespace socnav::integration {
namespace {

using std::chrono::seconds;
using test_support::WaitBudget;

// The lines of every replay log under <run_dir>/logs that say a batch was dropped or not stored
// (a dropped batch is skipped and acknowledged), each after its file's name, for a failure message.
std::string ReplayDropLines(const std::string& run_dir) {
  std::string lines;
  std::error_code error;
  for (std::filesystem::directory_iterator it(run_dir + "/logs", error), end; !error && it != end;
       it.increment(error)) {
    const std::string file = it->path().filename().string();
    if (file.rfind("replay", 0) != 0) continue;
    std::istringstream in(test_support::ReadText(it->path()));
    for (std::string line; std::getline(in, line);) {
      if (line.find("dropped batch") != std::string::npos ||
          line.find("not stored") != std::string::npos) {
        lines += file + ": " + line + "\n";
      }
    }
  }
  return lines.empty() ? "no replay log names a dropped or unstored batch\n" : lines;
}

constexpr uint32_t kDomain = 69;

// One monitor.csv row.
struct StatRow {
  double time_s = 0;
  std::string process;
  std::string name;
  double value = 0;
};

// The rows of run_dir/monitor.csv (time_s,process,role,name,value) in file order; a torn last
// line (the monitor is writing) is left out.
std::vector<StatRow> ReadStats(const std::string& run_dir) {
  std::vector<StatRow> rows;
  std::istringstream in(ReadFile(run_dir + "/monitor.csv"));
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream fields(line);
    for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
    if (f.size() != 5 || in.eof()) continue;
    rows.push_back({std::stod(f[0]), f[1], f[3], std::stod(f[4])});
  }
  return rows;
}

// The values of stat `name` of `process`, in the sender's time order, each with the restart
// count reported in the same sample (the rows of one sample share its time).
std::vector<std::pair<double, StatRow>> Series(const std::vector<StatRow>& rows,
                                               const std::string& process,
                                               const std::string& name) {
  std::map<double, double> restarts;
  for (const StatRow& r : rows) {
    if (r.process == process && r.name == "restarts") restarts[r.time_s] = r.value;
  }
  std::vector<std::pair<double, StatRow>> out;
  for (const StatRow& r : rows) {
    if (r.process != process || r.name != name) continue;
    const auto it = restarts.find(r.time_s);
    out.emplace_back(it == restarts.end() ? -1.0 : it->second, r);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.second.time_s < b.second.time_s; });
  return out;
}

// The largest value of stat `name` of `process` reported with restart count `restarts` (-1
// when there is none).
double MaxOf(const std::vector<StatRow>& rows, const std::string& process, const std::string& name,
             double restarts) {
  double best = -1;
  for (const auto& [r, row] : Series(rows, process, name)) {
    if (r == restarts) best = std::max(best, row.value);
  }
  return best;
}

// The (actor, sequence) pairs of every step batch in the replay's segment log under run_dir.
std::map<uint32_t, std::set<uint64_t>> StoredBatches(const std::string& run_dir) {
  replay::RecoveryReport report;
  std::map<uint32_t, std::set<uint64_t>> stored;
  for (const replay::StepBatch& b : test_support::ReadStoredBatches(run_dir + "/replay", &report)) {
    stored[b.actor].insert(b.sequence);
  }
  EXPECT_EQ(report.corrupt_records, 0u);
  return stored;
}

TEST(SupervisedCluster, SurvivesTheLossOfEachProcessWithoutLosingAcknowledgedBatches) {
  const std::string dir = FreshDir("integration", "survive_kills");
  const std::string run_dir = dir + "/run";
  // The tests' cluster settings and frequent checkpoints, each merged over what precedes it.
  Launch launch(
      dir, run_dir, kDomain, {"--all", "--max-restarts", "2"},
      "\n# socnav-overlay: the tests' cluster settings\n" +
          ReadFile(std::string(SOCNAV_SOURCE_DIR) + "/tests/support/smoke_cluster.textproto") +
          "\n# socnav-overlay: frequent checkpoints\nlearner { checkpoint_every: 8 }\n");
  // What a failing assertion prints: launch.sh's output and every process's log.
  const auto logs = [&] { return launch.output() + test_support::LogTails(run_dir + "/logs"); };
  // Every wait below takes its time from this budget, so that a slow failure ends in an
  // assertion with the logs above before ctest's 480 s timeout ends the test without them.
  const WaitBudget budget(seconds(420));

  // Up: the learner has published and trained, the robot drives a policy, the model server has
  // a trained ensemble to reload.
  ASSERT_TRUE(WaitUntil(
      [&] {
        if (!launch.child().Running()) return true;  // failed: said below
        const std::vector<StatRow> rows = ReadStats(run_dir);
        return MaxOf(rows, "learner", "policy_version", 0) >= 3 &&
               MaxOf(rows, "robot", "swaps", 0) >= 1 &&
               MaxOf(rows, "modelserver", "model_version", 0) >= 1 &&
               MaxOf(rows, "actor-1", "acknowledged_sequence", 0) >= 1;
      },
      budget.Left(seconds(240))))
      << "the cluster did not come up\n"
      << logs();
  ASSERT_TRUE(launch.child().Running()) << logs();

  // The model server's quality report of its first training reaches the monitor's CSV: the
  // elites' 1-step errors next to the kinematic copy's, on fresh samples it never trained on.
  const auto quality = [](const std::vector<StatRow>& rows, const char* name) {
    return MaxOf(rows, "modelserver", name, 0);
  };
  ASSERT_TRUE(WaitUntil([&] { return quality(ReadStats(run_dir), "quality_samples") >= 1; },
                        budget.Left(seconds(30))))
      << logs();
  const std::vector<StatRow> first = ReadStats(run_dir);
  for (const char* name : {"prediction_mse", "copy_mse", "copy_iou", "prediction_iou"}) {
    EXPECT_GE(quality(first, name), 0.0) << name;
    EXPECT_LE(quality(first, name), 1.0) << name;
  }
  EXPECT_GE(quality(first, "reward_mse"), 0.0);

  for (const std::string victim : {"actor-1", "modelserver", "learner", "replay", "robot"}) {
    const pid_t pid = PidsOf(run_dir, victim).at(0);
    ASSERT_EQ(kill(pid, SIGKILL), 0) << victim;
    // Back: restarted once, and its new run publishes (reporting that restart).
    ASSERT_TRUE(WaitUntil(
        [&] {
          return PidsOf(run_dir, victim).size() == 2 &&
                 MaxOf(ReadStats(run_dir), victim, "restarts", 1) == 1;
        },
        budget.Left(seconds(120))))
        << victim << " did not come back\n"
        << logs();
  }
  const std::string learner_log = ReadFile(run_dir + "/logs/learner.log");
  EXPECT_EQ(Count(learner_log, "resumed from "), 1u) << learner_log;
  EXPECT_NE(ReadFile(run_dir + "/logs/modelserver.log").find("resumed model version "),
            std::string::npos);
  EXPECT_EQ(Count(ReadFile(run_dir + "/logs/replay.log"), "serving on DDS domain"), 2u);
  // The resumed learner publishes again, and its weights reach the restarted robot.
  const double version_before = MaxOf(ReadStats(run_dir), "learner", "policy_version", 0);
  ASSERT_TRUE(WaitUntil(
      [&] {
        const std::vector<StatRow> rows = ReadStats(run_dir);
        return MaxOf(rows, "learner", "policy_version", 1) > version_before &&
               MaxOf(rows, "robot", "policy_version", 1) > 0;
      },
      budget.Left(seconds(120))))
      << "the resumed learner's weights did not reach the robot\n"
      << logs();

  launch.child().Signal(SIGTERM);
  ASSERT_EQ(ExitCode(launch.child().Wait(budget.Left(seconds(60)))), 0)
      << "launch.sh did not stop cleanly on SIGTERM\n"
      << logs();
  for (const std::string name :
       {"replay", "monitor", "learner", "modelserver", "robot", "actor-0", "actor-1"}) {
    EXPECT_EQ(PidsOf(run_dir, name).size(), name == "monitor" || name == "actor-0" ? 1u : 2u)
        << name;
  }

  const std::vector<StatRow> rows = ReadStats(run_dir);
  // Versions: the learner's across its restart; every other process's within one run of it.
  double newest = 0;
  for (const auto& [restarts, row] : Series(rows, "learner", "policy_version")) {
    EXPECT_GE(row.value, newest) << "the learner's policy version went down at " << row.time_s;
    newest = std::max(newest, row.value);
  }
  for (const std::string p : {"robot", "actor-0", "actor-1", "modelserver", "replay"}) {
    std::map<double, double> newest_per_run;
    for (const auto& [restarts, row] : Series(rows, p, "policy_version")) {
      EXPECT_GE(row.value, newest_per_run[restarts]) << p << " at " << row.time_s;
      newest_per_run[restarts] = std::max(newest_per_run[restarts], row.value);
    }
  }
  // The robot ticked through the four other kills: its first run's stats keep coming about once
  // a second with more ticks each time.
  const auto ticks = Series(rows, "robot", "ticks");
  double last_t = -1, last_ticks = -1;
  for (const auto& [restarts, row] : ticks) {
    if (restarts != 0) continue;
    if (last_t >= 0) {
      EXPECT_LE(row.time_s - last_t, 5.0) << "the robot's stats stopped at " << last_t;
      EXPECT_GT(row.value, last_ticks) << "the robot stopped ticking at " << last_t;
    }
    last_t = row.time_s;
    last_ticks = row.value;
  }
  EXPECT_GT(last_ticks, 0);

  // No acknowledged batch is lost: each actor's batches 1..its newest watermark are stored.
  const std::map<uint32_t, std::set<uint64_t>> stored = StoredBatches(run_dir);
  for (uint32_t actor : {0u, 1u}) {
    const std::string name = "actor-" + std::to_string(actor);
    double acknowledged = 0;
    for (const auto& [restarts, row] : Series(rows, name, "acknowledged_sequence")) {
      acknowledged = std::max(acknowledged, row.value);
    }
    ASSERT_GE(acknowledged, 1) << name;
    const auto it = stored.find(actor);
    ASSERT_NE(it, stored.end()) << name << " has nothing stored";
    std::vector<uint64_t> missing;
    for (uint64_t s = 1; s <= static_cast<uint64_t>(acknowledged); ++s) {
      if (it->second.count(s) == 0) missing.push_back(s);
    }
    std::printf("%s: %llu batches acknowledged, %zu stored, %zu of them missing\n", name.c_str(),
                static_cast<unsigned long long>(acknowledged), it->second.size(), missing.size());
    EXPECT_TRUE(missing.empty()) << name << ": " << missing.size() << " of "
                                 << static_cast<uint64_t>(acknowledged)
                                 << " acknowledged batches are not in the log, the first "
                                 << missing.front() << "\n"
                                 << ReplayDropLines(run_dir);
  }
}

}  // namespace
}  // namespace socnav::integration
