// mbpo.schedule STRICT across processes (socnav-replay, socnav-learner, N socnav-actor and, for
// the model-based method, socnav-modelserver, on loopback): once the actors stop and the learner
// has caught up, its updates divided by the stored main-agent env steps after the replay's
// min_size_to_sample are within 5 % of G, whatever the number of actors.

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "common/dds/participant.h"
#include "tests/support/child_process.h"
#include "tests/support/cluster_config.h"
#include "tests/support/stats_watcher.h"
#include "tests/support/test_cluster.h"
#include "tests/support/wait_until.h"

namespace socnav {
namespace {

using std::chrono::seconds;
using test_support::ChildProcess;
using test_support::ClusterStats;
using test_support::MaxOf;
using test_support::WaitBudget;

constexpr double kG = 2.0;
constexpr double kWarmup = 40.0;        // replay.min_size_to_sample = mbpo.warmup_steps
constexpr double kStoredAfter = 240.0;  // env steps after the warm-up before the actors stop

struct ScheduleCase {
  const char* name;
  uint32_t domain;
  int actors;
  bool model_based;  // real_ratio 0.5 with the model server, else model-free (real_ratio 1)
};

class StrictSchedule : public ::testing::TestWithParam<ScheduleCase> {};

std::string CaseConfig(const ScheduleCase& c) {
  // Batches of 8: 4 or 8 real items per update, so 8 or 16 samples per insert at G = 2; the
  // error buffer is two inserts' worth.
  std::string text = test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR);
  text += "\n# socnav-overlay: the STRICT schedule\n";
  text += "mbpo { schedule: STRICT updates_per_step: 2 warmup_steps: 40 real_ratio: ";
  text += c.model_based ? "0.5 }\nreplay { error_buffer: 16" : "1.0 }\nreplay { error_buffer: 32";
  text += " min_size_to_sample: 40 }\nactor { max_unacked_batches: 4 }\n";
  return text;
}

TEST_P(StrictSchedule, UpdatesPerStoredStepEndWithinFivePercentOfG) {
  const ScheduleCase& c = GetParam();
  test_support::TestCluster cluster(::testing::TempDir() + "/socnav_strict_" + c.name,
                                    CaseConfig(c), c.domain);
  common::dds::Domain domain(test_support::TestDomainOptions(c.domain));
  common::dds::Participant participant(domain);
  test_support::StatsWatcher watcher(participant);

  // Every wait below takes its time from this budget, so that a slow failure ends in an
  // assertion with the logs before ctest's 300 s timeout ends the test without them.
  const WaitBudget budget(seconds(270));
  std::vector<ChildProcess*> servers;  // in start order
  servers.push_back(cluster.Launch(SOCNAV_REPLAY_BIN, "replay", {"--run-dir", cluster.dir()}));
  if (c.model_based) {
    servers.push_back(
        cluster.Launch(SOCNAV_MODELSERVER_BIN, "modelserver", {"--run-dir", cluster.dir()}));
  }
  servers.push_back(cluster.Launch(SOCNAV_LEARNER_BIN, "learner", {"--run-dir", cluster.dir()}));
  std::vector<ChildProcess*> actors;
  for (int i = 1; i <= c.actors; ++i) {
    actors.push_back(cluster.Launch(SOCNAV_ACTOR_BIN, "actor-" + std::to_string(i),
                                    {"--actor-id", std::to_string(i)}));
  }
  const auto logs = [&] { return cluster.Logs(); };

  ASSERT_TRUE(watcher.WaitFor(
      [](const ClusterStats& s) {
        return MaxOf(s, "learner", "env_inserts") >= kWarmup + kStoredAfter;
      },
      budget.Left(seconds(240))))
      << "learner saw " << MaxOf(watcher.Poll(), "learner", "env_inserts") << " env inserts\n"
      << logs();
  // While running, the learner is never far ahead of or behind the schedule.
  const ClusterStats running = watcher.Poll();
  const double running_ratio = MaxOf(running, "learner", "updates_per_env_step");
  EXPECT_GT(running_ratio, 0.5 * kG) << logs();
  EXPECT_LT(running_ratio, 1.5 * kG) << logs();

  for (ChildProcess* actor : actors) {
    EXPECT_EQ(test_support::ExitCode(actor->Stop(SIGTERM, budget.Left(seconds(20)))), 0) << logs();
  }
  // The learner catches up with what was stored and then waits: its counts stop moving.
  double updates = -1.0, inserts = -1.0;
  auto last_change = std::chrono::steady_clock::now();
  const bool settled = watcher.WaitFor(
      [&](const ClusterStats& s) {
        const double u = MaxOf(s, "learner", "updates");
        const double e = MaxOf(s, "learner", "env_inserts");
        const auto now = std::chrono::steady_clock::now();
        if (u != updates || e != inserts) last_change = now;
        updates = u;
        inserts = e;
        return now - last_change >= seconds(4);
      },
      budget.Left(seconds(90)));
  ASSERT_TRUE(settled) << "learner updates " << updates << ", env inserts " << inserts << "\n"
                       << logs();
  const double ratio = updates / (inserts - kWarmup);
  EXPECT_NEAR(ratio, kG, 0.05 * kG) << updates << " updates for " << inserts
                                    << " stored env steps (" << kWarmup << " of warm-up)\n"
                                    << logs();

  // Newest first, as StopAll would, but each within the budget; StopAll then checks the statuses.
  for (auto it = servers.rbegin(); it != servers.rend(); ++it) {
    (*it)->Stop(SIGTERM, budget.Left(seconds(20)));
  }
  EXPECT_EQ(cluster.StopAll(), "");
}

INSTANTIATE_TEST_SUITE_P(Cluster, StrictSchedule,
                         ::testing::Values(ScheduleCase{"one_actor_model_based", 83, 1, true},
                                           ScheduleCase{"three_actors_model_free", 84, 3, false}),
                         [](const ::testing::TestParamInfo<ScheduleCase>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace socnav
