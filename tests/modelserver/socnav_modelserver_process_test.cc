// The socnav-modelserver binary (SOCNAV_MODELSERVER_BIN) started by fork/exec: a bad config exits
// 2 with one line; beside a real socnav-replay (SOCNAV_REPLAY_BIN) on domain 171 it publishes
// Stats, takes the learner's policy weights and stops cleanly on SIGTERM.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "common/config_loader.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"
#include "common/policy_net.h"
#include "common/policy_weights.h"
#include "tests/support/child_process.h"
#include "tests/support/cluster_config.h"
#include "tests/support/stats_watcher.h"

namespace socnav::modelserver {
namespace {

namespace fs = std::filesystem;
using std::chrono::seconds;
using test_support::ChildProcess;
using test_support::ClusterStats;

constexpr uint32_t kDomain = 171;

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/socnav_modelserver_process_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string WriteConfig(const std::string& dir, const std::string& text) {
  const std::string path = dir + "/config.textproto";
  std::ofstream(path) << text;
  return path;
}

int ExitCode(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

TEST(ModelServerProcess, BadConfigExits2NamingIt) {
  const std::string dir = FreshDir("bad");
  for (const std::string& text : {std::string("modelserver { dataset_size: 1 }\n"),
                                  std::string("encoder { kind: ANGLE_RANGE }\n")}) {
    ChildProcess child({SOCNAV_MODELSERVER_BIN, "--config", WriteConfig(dir, text)},
                       dir + "/modelserver.log");
    const int status = child.Stop(0, seconds(60));
    EXPECT_EQ(ExitCode(status), 2) << child.Log();
    EXPECT_NE(child.Log().find("socnav-modelserver: bad config:"), std::string::npos)
        << child.Log();
    fs::remove(dir + "/modelserver.log");
  }
}

TEST(ModelServerProcess, BesideAReplayPublishesStatsTakesWeightsAndStopsCleanly) {
  const std::string dir = FreshDir("replay");
  const std::string text = test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR);
  const std::string config = WriteConfig(dir, text);
  const std::string domain = std::to_string(kDomain);
  ChildProcess replay({SOCNAV_REPLAY_BIN, "--config", config, "--run-dir", dir, "--domain", domain},
                      dir + "/replay.log");
  ChildProcess server(
      {SOCNAV_MODELSERVER_BIN, "--config", config, "--run-dir", dir, "--domain", domain},
      dir + "/modelserver.log");

  config::Config cfg = common::LoadConfig(config);
  cfg.mutable_dds()->set_domain_id(kDomain);
  const auto dds_domain = common::dds::OpenDomain(cfg.dds());
  const common::dds::Participant participant(*dds_domain);
  test_support::StatsWatcher watcher(participant);
  const auto modelserver = [](const ClusterStats& s) {
    const auto it = s.find("modelserver");
    return it != s.end() && it->second.role == "modelserver" ? &it->second : nullptr;
  };
  ASSERT_TRUE(watcher.WaitFor([&](const ClusterStats& s) { return modelserver(s) != nullptr; },
                              seconds(120)))
      << server.Log();
  const test_support::ProcessStats* stats = modelserver(watcher.Poll());
  for (const char* name :
       {"model_version", "trainings", "holdout_loss", "prediction_mse", "imagined_total",
        "imagined_per_s", "policy_version", "rollout_length", "env_inserts"}) {
    EXPECT_EQ(stats->Get(name, -1.0), 0.0) << name << " before any env data or weights";
  }

  common::WeightsPublisher publisher(cfg, participant);
  torch::manual_seed(1);
  const auto actor = std::make_shared<common::PolicyActor>(cfg);
  publisher.Publish(*actor, 5);
  EXPECT_TRUE(watcher.WaitFor(
      [&](const ClusterStats& s) {
        return modelserver(s) != nullptr && modelserver(s)->Get("policy_version") == 5.0;
      },
      seconds(120)))
      << server.Log();

  EXPECT_EQ(ExitCode(server.Stop(SIGTERM, seconds(60))), 0) << server.Log();
  EXPECT_NE(server.Log().find("stopped: model version 0"), std::string::npos) << server.Log();
  EXPECT_EQ(ExitCode(replay.Stop(SIGTERM, seconds(60))), 0) << replay.Log();
}

}  // namespace
}  // namespace socnav::modelserver
