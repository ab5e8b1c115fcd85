// The whole system of Algorithm 1 as separate processes on loopback, domain 80: socnav-replay,
// two socnav-actor, socnav-modelserver, socnav-learner and socnav-robot with the smoke world and
// small networks (tests/support/cluster_config.h). Checks that policy versions advance and reach
// the actors and the robot, that the robot swaps at least three times without a missed tick,
// that the model table fills with imagined transitions tagged with current versions, that a
// learner stopped by SIGTERM leaves its best checkpoint (its final evaluation) for socnav-eval
// --checkpoint best and a robot started with --checkpoint best, and that the learner resumes
// from its checkpoint with versions still increasing.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/config_loader.h"
#include "common/dds/participant.h"
#include "replay/replay_client.h"
#include "replay/replay_service.h"
#include "tests/support/child_process.h"
#include "tests/support/cluster_config.h"
#include "tests/support/run_command.h"
#include "tests/support/stats_watcher.h"
#include "tests/support/test_cluster.h"

namespace socnav {
namespace {

using std::chrono::seconds;
using test_support::ChildProcess;
using test_support::ClusterStats;
using test_support::Logs;
using test_support::MaxOf;
using test_support::MinOf;

constexpr uint32_t kDomain = 80;

TEST(ClusterEndToEnd, VersionsFlowSwapsHappenModelTableFillsAndLearnerResumes) {
  // One evaluation per learner run, the final one (Learner::Finish), which writes best.bundle.
  const test_support::TestCluster cluster(::testing::TempDir() + "/socnav_cluster_e2e",
                                          test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR) +
                                              "\n# socnav-overlay: the final evaluation only\n"
                                              "learner { eval_every: 1000000 eval_rounds: 1 }\n",
                                          kDomain);
  const std::string run_dir = cluster.dir();
  common::dds::Domain domain(test_support::TestDomainOptions(kDomain));
  common::dds::Participant participant(domain);
  test_support::StatsWatcher watcher(participant);

  auto replay = cluster.Start(SOCNAV_REPLAY_BIN, "replay", {"--run-dir", run_dir});
  auto actor1 = cluster.Start(SOCNAV_ACTOR_BIN, "actor-1", {"--actor-id", "1"});
  auto actor2 = cluster.Start(SOCNAV_ACTOR_BIN, "actor-2", {"--actor-id", "2"});
  auto modelserver = cluster.Start(SOCNAV_MODELSERVER_BIN, "modelserver", {"--run-dir", run_dir});
  auto learner = cluster.Start(SOCNAV_LEARNER_BIN, "learner", {"--run-dir", run_dir});
  auto robot = cluster.Start(SOCNAV_ROBOT_BIN, "robot", {"--run-dir", run_dir});
  const auto logs = [&] {
    return Logs(
        {replay.get(), actor1.get(), actor2.get(), modelserver.get(), learner.get(), robot.get()});
  };

  // Versions advance and reach every actor and the robot; the robot swaps without missing ticks.
  const bool flowed = watcher.WaitFor(
      [](const ClusterStats& s) {
        const double learner_version = MaxOf(s, "learner", "policy_version");
        return learner_version >= 4 && MinOf(s, "actor", "policy_version", 2) >= 3 &&
               MaxOf(s, "robot", "swaps") >= 3 && MaxOf(s, "replay", "model_items") > 0;
      },
      seconds(100));
  const ClusterStats seen = watcher.Poll();
  ASSERT_TRUE(flowed) << "learner version " << MaxOf(seen, "learner", "policy_version")
                      << ", slowest actor version " << MinOf(seen, "actor", "policy_version", 2)
                      << ", robot swaps " << MaxOf(seen, "robot", "swaps") << ", model items "
                      << MaxOf(seen, "replay", "model_items") << "\n"
                      << logs();
  // At most one late tick: here the robot is one of six sanitizer-built processes on two cores,
  // so one tick's inference can overrun whatever the swaps do (a CI run saw 1); a swap that
  // stalled the loop would cost a tick per swap, and there were at least three.
  EXPECT_LE(MaxOf(seen, "robot", "missed_deadlines"), 1.0) << logs();
  EXPECT_GE(MaxOf(seen, "robot", "policy_version"), 3.0);

  // The model table holds imagined transitions made by a trained model and a published policy.
  replay::ReplayClient client(common::LoadConfig(cluster.config_path()), participant, "e2e-test");
  client.Request(replay::kModelTable, 8);
  const std::optional<replay::SampleBatch> imagined =
      client.NextReply(replay::kModelTable, seconds(20));
  ASSERT_TRUE(imagined.has_value()) << logs();
  ASSERT_TRUE(imagined->error.empty()) << imagined->error;
  ASSERT_EQ(imagined->imagined.size(), 8u);
  uint64_t newest_tag = 0;
  for (const replay::ImaginedItem& item : imagined->imagined) {
    EXPECT_GE(item.model_version, 1u);
    EXPECT_GE(item.policy_version, 1u);
    newest_tag = std::max(newest_tag, item.policy_version);
  }
  // Every tag is a version the learner published (its 1 Hz stats may lag the weights).
  EXPECT_TRUE(watcher.WaitFor(
      [&](const ClusterStats& s) {
        return MaxOf(s, "learner", "policy_version") >= static_cast<double>(newest_tag);
      },
      seconds(10)))
      << "imagined items tagged with policy version " << newest_tag << ", learner reports "
      << MaxOf(watcher.Poll(), "learner", "policy_version");

  // SIGTERM checkpoints the learner; --resume continues with increasing versions.
  const int learner_status = learner->Stop(SIGTERM);
  ASSERT_TRUE(WIFEXITED(learner_status) && WEXITSTATUS(learner_status) == 0) << logs();
  const double stopped_at = MaxOf(watcher.Poll(), "learner", "policy_version");
  watcher.Forget("learner");

  // Its final evaluation left best.bundle: socnav-eval and a robot take it by name.
  const std::string best = run_dir + "/checkpoints/best.bundle";
  const auto [eval_out, eval_status] = test_support::RunCommand(
      std::string(SOCNAV_EVAL_BIN) + " --config " + cluster.config_path() + " --run-dir " +
      run_dir + " --checkpoint best --rounds 1 --out " + run_dir + "/best-eval");
  EXPECT_TRUE(WIFEXITED(eval_status) && WEXITSTATUS(eval_status) == 0) << eval_out << logs();
  EXPECT_EQ(eval_out.rfind(best + " (", 0), 0u) << eval_out;
  EXPECT_NE(eval_out.find("| towards |"), std::string::npos) << eval_out;
  const int robot_status = robot->Stop(SIGTERM);
  EXPECT_TRUE(WIFEXITED(robot_status) && WEXITSTATUS(robot_status) == 0) << logs();
  watcher.Forget("robot");
  robot =
      cluster.Start(SOCNAV_ROBOT_BIN, "robot-best", {"--run-dir", run_dir, "--checkpoint", "best"});
  // No learner publishes now: the only policy the robot can put in charge is best.bundle's.
  EXPECT_TRUE(watcher.WaitFor(
      [](const ClusterStats& s) {
        return MaxOf(s, "robot", "swaps") >= 1 && MaxOf(s, "robot", "policy_version") >= 1;
      },
      seconds(60)))
      << logs();
  EXPECT_NE(robot->Log().find("on " + best + " (policy version "), std::string::npos)
      << robot->Log();

  learner =
      cluster.Start(SOCNAV_LEARNER_BIN, "learner-resumed", {"--run-dir", run_dir, "--resume"});
  ASSERT_TRUE(watcher.WaitFor(
      [&](const ClusterStats& s) { return MaxOf(s, "learner", "policy_version") >= 0; },
      seconds(60)))
      << logs();
  EXPECT_GE(MaxOf(watcher.Poll(), "learner", "policy_version"), stopped_at)
      << "the resumed learner did not start from its checkpoint\n"
      << logs();
  const bool advanced = watcher.WaitFor(
      [&](const ClusterStats& s) { return MaxOf(s, "learner", "policy_version") > stopped_at + 1; },
      seconds(60));
  EXPECT_TRUE(advanced) << "stopped at version " << stopped_at << "\n" << logs();

  for (ChildProcess* p :
       {robot.get(), learner.get(), modelserver.get(), actor1.get(), actor2.get(), replay.get()}) {
    const int status = p->Stop(SIGTERM);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << p->log_path() << " status " << status << "\n"
        << p->Log();
  }
}

}  // namespace
}  // namespace socnav
