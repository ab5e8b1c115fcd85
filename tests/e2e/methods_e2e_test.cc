// Each of the paper's five methods (deploy/configs/methods/*.textproto over the smoke cluster
// config) trains end to end as separate processes on loopback: socnav-replay, one socnav-actor,
// socnav-learner and, for the model-based `ours` only, socnav-modelserver. Policy versions advance
// and reach the actor, and the learner's final checkpoint loads in socnav-eval, which writes the
// Table II layout for the four scenarios.

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common/dds/participant.h"
#include "tests/support/child_process.h"
#include "tests/support/cluster_config.h"
#include "tests/support/read_file.h"
#include "tests/support/stats_watcher.h"
#include "tests/support/test_cluster.h"

namespace socnav {
namespace {

using test_support::ReadText;

namespace fs = std::filesystem;
using std::chrono::seconds;
using test_support::ChildProcess;
using test_support::ClusterStats;
using test_support::MaxOf;

struct MethodCase {
  const char* name;    // the test's
  const char* method;  // deploy/configs/methods/<method>.textproto
  uint32_t domain;
  bool model_based;
};

class Method : public ::testing::TestWithParam<MethodCase> {};

// The newest ckpt-*.bundle under `dir` (by name: the update count is zero-padded), or "".
std::string NewestCheckpoint(const std::string& dir) {
  std::string newest;
  if (!fs::is_directory(dir)) return newest;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("ckpt-", 0) == 0 && entry.path().extension() == ".bundle" &&
        entry.path().string() > newest) {
      newest = entry.path().string();
    }
  }
  return newest;
}

TEST_P(Method, TrainsEndToEndAndItsCheckpointLoadsInSocnavEval) {
  const MethodCase& c = GetParam();
  const std::string overlay =
      std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/methods/" + c.method + ".textproto";
  const std::string text = test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR) +
                           "\n# socnav-overlay: " + c.method + "\n" + ReadText(overlay);
  test_support::TestCluster cluster(::testing::TempDir() + "/socnav_method_" + c.name, text,
                                    c.domain);
  common::dds::Domain domain(test_support::TestDomainOptions(c.domain));
  common::dds::Participant participant(domain);
  test_support::StatsWatcher watcher(participant);

  cluster.Launch(SOCNAV_REPLAY_BIN, "replay", {"--run-dir", cluster.dir()});
  if (c.model_based) {
    cluster.Launch(SOCNAV_MODELSERVER_BIN, "modelserver", {"--run-dir", cluster.dir()});
  }
  cluster.Launch(SOCNAV_ACTOR_BIN, "actor", {"--actor-id", "1"});
  ChildProcess* learner =
      cluster.Launch(SOCNAV_LEARNER_BIN, "learner", {"--run-dir", cluster.dir()});
  const auto logs = [&] { return cluster.Logs(); };

  // A model-based learner can reach version 4 before the first rollouts reach it (the model
  // server trains first): wait for both, within the same deadline.
  ASSERT_TRUE(watcher.WaitFor(
      [&c](const ClusterStats& s) {
        return MaxOf(s, "learner", "policy_version") >= 4 &&
               MaxOf(s, "actor", "policy_version") >= 3 &&
               (!c.model_based || MaxOf(s, "learner", "imagined_items") > 0.0);
      },
      seconds(150)))
      << "learner version " << MaxOf(watcher.Poll(), "learner", "policy_version")
      << ", actor version " << MaxOf(watcher.Poll(), "actor", "policy_version")
      << ", imagined items " << MaxOf(watcher.Poll(), "learner", "imagined_items") << "\n"
      << logs();
  if (c.model_based) {
    EXPECT_GT(MaxOf(watcher.Poll(), "learner", "imagined_items"), 0.0) << logs();
  } else {
    EXPECT_LE(MaxOf(watcher.Poll(), "learner", "imagined_items"), 0.0) << logs();
  }
  ASSERT_EQ(test_support::ExitCode(learner->Stop(SIGTERM)), 0) << logs();

  const std::string checkpoint = NewestCheckpoint(cluster.dir() + "/checkpoints");
  ASSERT_FALSE(checkpoint.empty()) << logs();
  const std::string out = cluster.dir() + "/eval";
  ChildProcess eval({SOCNAV_EVAL_BIN, "--config", cluster.config_path(), "--checkpoint", checkpoint,
                     "--rounds", "1", "--out", out},
                    cluster.dir() + "/logs/eval.log");
  ASSERT_EQ(test_support::ExitCode(eval.Wait(seconds(120))), 0) << eval.Log();
  const std::string table = ReadText(out + "/table.csv");
  for (const char* scenario : {"crossing", "passing", "random", "towards"}) {
    EXPECT_NE(table.find(std::string("\n") + scenario + ","), std::string::npos)
        << scenario << " missing from\n"
        << table;
  }

  EXPECT_EQ(cluster.StopAll(), "");
}

INSTANTIATE_TEST_SUITE_P(Paper, Method,
                         ::testing::Values(MethodCase{"ours", "ours", 85, true},
                                           MethodCase{"ours_wo_1", "ours-wo-1", 86, false},
                                           MethodCase{"ours_wo_20", "ours-wo-20", 87, false},
                                           MethodCase{"fdmca", "fdmca", 88, false},
                                           MethodCase{"mnds", "mnds", 89, false}),
                         [](const ::testing::TestParamInfo<MethodCase>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace socnav
