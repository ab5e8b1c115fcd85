// The socnav-modelserver binary (SOCNAV_MODELSERVER_BIN) started by fork/exec: a bad config exits
// 2 with one line; beside a real socnav-replay (SOCNAV_REPLAY_BIN) on domain 171 it publishes
// Stats, takes the learner's policy weights and stops cleanly on SIGTERM; on domain 172, fed env
// data by the test, a SIGTERM in the middle of an endless training stops it at once.

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/config_loader.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "common/nn/policy_net.h"
#include "common/weights/policy_weights.h"
#include "tests/replay/test_records.h"
#include "tests/support/child_process.h"
#include "tests/support/cluster_config.h"
#include "tests/support/identities.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/stats_watcher.h"
#include "tests/support/wait_until.h"

namespace socnav::modelserver {
namespace {

using test_support::WaitUntil;

namespace fs = std::filesystem;
using std::chrono::seconds;
using test_support::ChildProcess;
using test_support::ClusterStats;
using test_support::ExitCode;

constexpr uint32_t kDomain = 171;
constexpr uint32_t kTrainingDomain = 172;

// `text` plus the run's weights keys (made in dir/keys, as deploy/launch.sh does), written to
// dir/config.textproto; returns its path.
std::string WriteConfig(const std::string& dir, const std::string& text) {
  const std::string path = dir + "/config.textproto";
  std::ofstream(path) << text << test_support::WeightsKeysOverlay(dir);
  return path;
}

// A replay and a model server on `domain`, both reading `config` and logging into `dir`.
struct ReplayAndModelServer {
  ReplayAndModelServer(const std::string& dir, const std::string& config, uint32_t domain)
      : replay({SOCNAV_REPLAY_BIN, "--config", config, "--run-dir", dir, "--domain",
                std::to_string(domain)},
               dir + "/replay.log"),
        server({SOCNAV_MODELSERVER_BIN, "--config", config, "--run-dir", dir, "--domain",
                std::to_string(domain)},
               dir + "/modelserver.log") {}
  ChildProcess replay;
  ChildProcess server;
};

// `config`'s settings with DDS on `domain`, as the processes above read them.
config::Config ConfigOnDomain(const std::string& config, uint32_t domain) {
  config::Config cfg = common::LoadConfig(config);
  cfg.mutable_dds()->set_domain_id(domain);
  return cfg;
}

TEST(ModelServerProcess, BadConfigExits2NamingIt) {
  const std::string dir = test_support::FreshDir("modelserver_process", "bad");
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
  const std::string dir = test_support::FreshDir("modelserver_process", "replay");
  const std::string text = test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR);
  const std::string config = WriteConfig(dir, text);
  ReplayAndModelServer processes(dir, config, kDomain);
  ChildProcess& replay = processes.replay;
  ChildProcess& server = processes.server;
  const config::Config cfg = ConfigOnDomain(config, kDomain);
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

  common::weights::WeightsPublisher publisher(cfg, participant);
  torch::manual_seed(1);
  const auto actor = std::make_shared<common::nn::PolicyActor>(cfg);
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

TEST(ModelServerProcess, SigtermInTheMiddleOfATrainingStopsItAtOnceAndDiscardsIt) {
  const std::string dir = test_support::FreshDir("modelserver_process", "sigterm_training");
  // A training that would run for hours: only the stop check inside it can end it in time.
  std::string text = test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR);
  const std::pair<std::string, std::string> endless[] = {
      {"train_max_epochs: 1 ", "train_max_epochs: 100000 "},
      {"train_max_steps: 4 ", "train_max_steps: 1000000 "}};
  for (const auto& [from, to] : endless) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  const std::string config = WriteConfig(dir, text);
  ReplayAndModelServer processes(dir, config, kTrainingDomain);
  ChildProcess& replay = processes.replay;
  ChildProcess& server = processes.server;
  const config::Config cfg = ConfigOnDomain(config, kTrainingDomain);
  const auto dds_domain = common::dds::OpenDomain(cfg.dds());
  const common::dds::Participant participant(*dds_domain);
  common::dds::Topic<wire::TransitionBatch> topic(participant);
  common::dds::Writer<wire::TransitionBatch> batches(participant, topic,
                                                     common::dds::qos::Transitions());
  ASSERT_TRUE(batches.WaitForMatch(1, seconds(120))) << replay.Log();
  // Ten episodes of 12 steps: 110 transitions, above the warm-up of 40; policy version 0 is
  // known without any weights.
  common::dds::BatchEncoder encoder;
  for (uint64_t episode = 1; episode <= 10; ++episode) {
    std::vector<common::StepRecord> steps =
        replay::testing_records::MakeEpisode(1, episode, 12, cfg.laser().beams());
    for (common::StepRecord& r : steps) r.policy_version = 0;
    batches.Write(encoder.Encode(1, episode, steps));
  }
  ASSERT_TRUE(
      WaitUntil([&] { return server.Log().find("training model version 1") != std::string::npos; },
                seconds(120)))
      << server.Log() << replay.Log();
  std::this_thread::sleep_for(seconds(1));  // well inside the optimizer steps

  const auto sent = std::chrono::steady_clock::now();
  EXPECT_EQ(ExitCode(server.Stop(SIGTERM, seconds(60))), 0) << server.Log();
  // Generous for a sanitized build; the endless training itself would take hours.
  EXPECT_LT(std::chrono::steady_clock::now() - sent, seconds(20)) << server.Log();
  EXPECT_NE(server.Log().find("training of model version 1 stopped after"), std::string::npos)
      << server.Log();
  EXPECT_NE(server.Log().find("stopped: model version 0, 0 trainings"), std::string::npos)
      << server.Log();
  EXPECT_FALSE(fs::exists(dir + "/checkpoints/modelserver.bundle")) << "nothing complete to save";
  EXPECT_EQ(ExitCode(replay.Stop(SIGTERM, seconds(60))), 0) << replay.Log();
}

}  // namespace
}  // namespace socnav::modelserver
