// The robot: RobotController on a scripted driver (stands still without a policy, swaps only at
// the start of a tick, feeds the policy the actors' encoding, resets finished episodes), the
// sim-backed driver, RobotNode on loopback with bad and good weight blobs (domain 145) and
// starting on a checkpoint's actor (148), and the socnav-robot process (SOCNAV_ROBOT_BIN,
// fork/exec, domains 146, 147 and 149).

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <torch/torch.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "actors/robot_controller.h"
#include "actors/robot_node.h"
#include "actors/robot_sim_driver.h"
#include "common/config_loader.h"
#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/nn/policy_net.h"
#include "common/weights/policy_weights.h"
#include "common/weights/tensor_bundle.h"
#include "sim/encoders.h"
#include "sim/state_normalization.h"
#include "tests/actors/actor_test_util.h"
#include "tests/support/identities.h"
#include "tests/support/run_command.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/wait_until.h"

namespace socnav::actors {
namespace {

namespace dds = common::dds;
using std::chrono::milliseconds;
using std::chrono::seconds;
using test_support::WaitUntil;

// A driver whose readings are scripted per tick and which keeps every command it is sent.
class ScriptedDriver : public RobotDriver {
 public:
  explicit ScriptedDriver(uint32_t beams, uint64_t episode_ticks = 0)
      : beams_(beams), episode_ticks_(episode_ticks) {}
  RobotSensors Read() override { return Sensors(reads_++); }
  void Apply(const sim::Velocity& command) override {
    commands.push_back(command);
    ++in_episode_;
  }
  bool EpisodeOver() const override { return episode_ticks_ > 0 && in_episode_ >= episode_ticks_; }
  void Reset() override {
    ++resets;
    in_episode_ = 0;
  }
  // The readings of the n-th Read: a wall whose distance and the robot's pose change per tick.
  RobotSensors Sensors(uint64_t n) const {
    RobotSensors s;
    s.scan.assign(beams_, 0.5f + 0.1f * static_cast<float>(n % 7));
    s.odom = {0.05 * n, 0.01 * n, 0.02 * n};
    s.velocity = {0.1 * (n % 5), -0.2};
    s.goal_local = {3.0 - 0.1 * n, 1.0};
    return s;
  }

  std::vector<sim::Velocity> commands;
  uint64_t resets = 0;

 private:
  uint32_t beams_;
  uint64_t episode_ticks_;
  uint64_t reads_ = 0;
  uint64_t in_episode_ = 0;
};

// A policy with a fixed action that keeps the last batch it saw.
class FixedPolicy : public Policy {
 public:
  FixedPolicy(Action action, uint64_t version) : action_(action), version_(version) {}
  std::vector<Action> Act(const PolicyBatch& batch) override {
    seen = batch;
    ++calls;
    return std::vector<Action>(batch.size, action_);
  }
  uint64_t version() const override { return version_; }
  PolicyBatch seen;
  int calls = 0;

 private:
  Action action_;
  uint64_t version_;
};

TEST(RobotController, StandsStillUntilAPolicyArrivesAndSwapsAtTheStartOfATick) {
  const config::Config cfg = testing::SmallConfig();
  auto owned = std::make_unique<ScriptedDriver>(cfg.laser().beams());
  ScriptedDriver* driver = owned.get();
  RobotController controller(cfg, std::move(owned));
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());

  EXPECT_FALSE(controller.Tick().has_value());
  ASSERT_EQ(driver->commands.size(), 1u);
  EXPECT_EQ(driver->commands[0].v, 0.0);
  EXPECT_EQ(driver->commands[0].w, 0.0);
  EXPECT_EQ(controller.counters().policy_version, 0u);

  controller.Offer(std::make_shared<FixedPolicy>(Action{0.5f, -0.5f}, 3), 0);
  EXPECT_EQ(controller.counters().swaps, 0u);  // offered, not yet in charge
  const auto swap = controller.Tick();
  ASSERT_TRUE(swap.has_value());
  EXPECT_EQ(swap->version, 3u);
  const sim::Velocity want = sim::ActionToCommand(0.5, -0.5, limits);
  EXPECT_DOUBLE_EQ(driver->commands.back().v, want.v);
  EXPECT_DOUBLE_EQ(driver->commands.back().w, want.w);
  EXPECT_FALSE(controller.Tick().has_value());

  // Two offers between ticks: the newer one replaces the older in the standby slot.
  controller.Offer(std::make_shared<FixedPolicy>(Action{-1.0f, 0.0f}, 4), 0);
  controller.Offer(std::make_shared<FixedPolicy>(Action{1.0f, 1.0f}, 5), 0);
  EXPECT_EQ(controller.Tick()->version, 5u);
  const sim::Velocity full = sim::ActionToCommand(1.0, 1.0, limits);
  EXPECT_DOUBLE_EQ(driver->commands.back().v, full.v);
  const RobotCounters c = controller.counters();
  EXPECT_EQ(c.ticks, 4u);
  EXPECT_EQ(c.swaps, 2u);
  EXPECT_EQ(c.policy_version, 5u);
  EXPECT_GT(c.max_swap_latency_ms, 0.0);
}

TEST(RobotController, OfferWarmsThePolicyUpOnABlankStateAndEachPhaseIsTimed) {
  const config::Config cfg = testing::SmallConfig();
  RobotController controller(cfg, std::make_unique<ScriptedDriver>(cfg.laser().beams()));
  controller.Tick();  // no policy: only sensing and actuating
  RobotCounters c = controller.counters();
  EXPECT_GT(c.sense_ms_total, 0.0);
  EXPECT_GT(c.actuate_ms_total, 0.0);
  EXPECT_EQ(c.policy_ms_total, 0.0);

  auto policy = std::make_shared<FixedPolicy>(Action{0.0f, 0.0f}, 2);
  controller.Offer(policy, 0);
  EXPECT_EQ(policy->calls, 1) << "run once on the offering thread";
  EXPECT_EQ(policy->seen.size, 1u);
  EXPECT_EQ(policy->seen.laser_shape, sim::MakeEncoder(cfg)->shape());
  EXPECT_TRUE(std::all_of(policy->seen.laser.begin(), policy->seen.laser.end(),
                          [](float v) { return v == 0.0f; }));
  EXPECT_EQ(controller.counters().swaps, 0u);
  for (int i = 0; i < 3; ++i) controller.Tick();
  EXPECT_EQ(policy->calls, 4);
  c = controller.counters();
  EXPECT_EQ(c.swaps, 1u);
  EXPECT_GT(c.policy_ms_total, 0.0);
  EXPECT_GT(c.max_policy_ms, 0.0);
  EXPECT_LE(c.max_policy_ms, c.policy_ms_total);
}

// What the actors' encoder makes of the scripted readings first..last.
std::vector<float> ExpectedLaser(const config::Config& cfg, const ScriptedDriver& driver,
                                 uint64_t first, uint64_t last) {
  std::vector<sim::ScanFrame> frames;
  for (uint64_t n = first; n <= last; ++n) {
    const RobotSensors s = driver.Sensors(n);
    frames.push_back({s.scan, s.odom});
  }
  const auto encoder = sim::MakeEncoder(cfg);
  sim::ScanWindow window;
  const std::size_t skip =
      frames.size() > encoder->frames() ? frames.size() - encoder->frames() : 0;
  for (std::size_t i = skip; i < frames.size(); ++i) window.push_back(&frames[i]);
  std::size_t size = 1;
  for (int64_t d : encoder->shape()) size *= static_cast<std::size_t>(d);
  std::vector<float> out(size);
  encoder->Encode(window, out.data());
  return out;
}

TEST(RobotController, FeedsThePolicyTheActorsEncodingAndResetsFinishedEpisodes) {
  const config::Config cfg = testing::SmallConfig();  // 4 frames
  auto owned = std::make_unique<ScriptedDriver>(cfg.laser().beams(), 6);
  ScriptedDriver* driver = owned.get();
  RobotController controller(cfg, std::move(owned));
  auto policy = std::make_shared<FixedPolicy>(Action{0.0f, 0.0f}, 1);
  controller.Offer(policy, 0);
  for (int i = 0; i < 6; ++i) controller.Tick();  // reads 0..5: the stack holds 2..5

  EXPECT_EQ(policy->seen.size, 1u);
  EXPECT_EQ(policy->seen.laser, ExpectedLaser(cfg, *driver, 2, 5));
  const RobotSensors last = driver->Sensors(5);
  const auto velocity = sim::NormalizeVelocity(last.velocity, sim::LimitsFromConfig(cfg.sim()));
  const auto goal = sim::NormalizeGoal(last.goal_local);
  EXPECT_EQ(policy->seen.velocity, std::vector<float>(velocity.begin(), velocity.end()));
  EXPECT_EQ(policy->seen.goal, std::vector<float>(goal.begin(), goal.end()));
  EXPECT_EQ(driver->resets, 1u);
  EXPECT_EQ(controller.counters().episodes, 1u);

  // The new episode's stack starts from its own first reading only.
  controller.Tick();
  EXPECT_EQ(policy->seen.laser, ExpectedLaser(cfg, *driver, 6, 6));
  EXPECT_NE(policy->seen.laser, ExpectedLaser(cfg, *driver, 3, 6));
}

TEST(SimRobotDriver, EpisodesEndAndAreReset) {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_sim()->set_time_limit_s(1.0);
  auto owned = std::make_unique<SimRobotDriver>(cfg, 11);
  SimRobotDriver* driver = owned.get();
  EXPECT_EQ(driver->Read().scan.size(), cfg.laser().beams());
  RobotController controller(cfg, std::move(owned));  // no policy: the robot stands still
  for (int i = 0; i < 25; ++i) controller.Tick();     // 1 s episodes at 0.1 s per step
  EXPECT_GE(controller.counters().episodes, 2u);
  EXPECT_EQ(driver->env().world().agents()[0].status, sim::AgentStatus::kRunning);
}

dds::CycloneOptions TestOptions(uint32_t domain) {
  dds::CycloneOptions options;
  options.domain_id = domain;
  options.receive_buffer_bytes =
      std::min<uint64_t>(4ull << 20, dds::GrantableReceiveBuffer(dds::ReadRmemMax()));
  return options;
}

uint32_t Crc(const std::string& bytes) {
  return static_cast<uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

// Publishes `bytes` as `version` of cfg's architecture under `checksum`.
void PublishBytes(common::weights::WeightsPublisher& publisher, const config::Config& cfg,
                  uint64_t version, std::string bytes, uint32_t checksum) {
  torch::manual_seed(0);
  const common::nn::PolicyActor net(cfg);
  std::string arch = common::nn::ArchitectureId(cfg);
  wire::PolicyWeights w{};
  w.version = version;
  w.architecture_id = arch.data();
  w.architecture_hash = common::weights::ArchitectureHash(net);
  w.bundle._buffer = reinterpret_cast<uint8_t*>(bytes.data());
  w.bundle._length = w.bundle._maximum = static_cast<uint32_t>(bytes.size());
  w.checksum = checksum;
  publisher.PublishRaw(w);
}

std::string GoodBytes(const config::Config& cfg, uint64_t version) {
  torch::manual_seed(version);
  const common::nn::PolicyActor net(cfg);
  return common::weights::SerializeBundle(common::weights::MakeBundle(
      common::nn::ArchitectureId(cfg), common::weights::ArchitectureHash(net), version,
      {common::weights::ModuleEntry("actor", net)}));
}

TEST(RobotNode, RejectsBadBlobsWhileTheLoopKeepsTickingAndSwapsInGoodOnes) {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->set_rate_hz(100.0);
  dds::Domain domain(TestOptions(145));
  dds::Participant learner(domain);
  common::weights::WeightsPublisher publisher(cfg, learner);
  RobotNode node(cfg, std::make_unique<SimRobotDriver>(cfg, 3), domain);
  std::atomic<bool> stop{false};
  std::thread control([&] { node.Run(stop, std::chrono::nanoseconds(0)); });
  // Stops and joins the loop however the test ends (a failed ASSERT returns early).
  const auto stop_and_join = [&](std::thread* t) {
    stop = true;
    t->join();
  };
  std::unique_ptr<std::thread, decltype(stop_and_join)> joined(&control, stop_and_join);

  torch::manual_seed(1);
  publisher.Publish(common::nn::PolicyActor(cfg), 1);
  ASSERT_TRUE(WaitUntil([&] { return node.counters().control.policy_version == 1; }));

  const uint64_t ticks_before = node.counters().control.ticks;
  std::string corrupted = GoodBytes(cfg, 2);
  const uint32_t crc = Crc(corrupted);
  corrupted[corrupted.size() / 3] ^= 0x21;
  PublishBytes(publisher, cfg, 2, corrupted, crc);
  // The topic keeps the last sample only: a newer one would replace an untaken version 2.
  ASSERT_TRUE(WaitUntil([&] { return node.counters().weights_rejected == 1; }));
  std::string truncated = GoodBytes(cfg, 3);
  truncated.resize(truncated.size() / 2);
  PublishBytes(publisher, cfg, 3, truncated, Crc(truncated));
  ASSERT_TRUE(WaitUntil([&] { return node.counters().weights_rejected == 2; }));
  config::Config wide = cfg;
  wide.mutable_policy()->set_head_hidden(24);
  dds::Participant other(domain);
  common::weights::WeightsPublisher wrong(wide, other);
  torch::manual_seed(4);
  wrong.Publish(common::nn::PolicyActor(wide), 4);
  ASSERT_TRUE(WaitUntil([&] { return node.counters().weights_rejected == 3; }));
  // The loop went on under the old policy.
  const uint64_t ticks_after_bad = node.counters().control.ticks;
  ASSERT_TRUE(WaitUntil([&] { return node.counters().control.ticks > ticks_after_bad + 5; }));
  EXPECT_GT(ticks_after_bad, ticks_before);
  EXPECT_EQ(node.counters().control.policy_version, 1u);
  EXPECT_EQ(node.counters().control.swaps, 1u);

  torch::manual_seed(5);
  publisher.Publish(common::nn::PolicyActor(cfg), 5);
  ASSERT_TRUE(WaitUntil([&] { return node.counters().control.policy_version == 5; }));
  const uint64_t ticks_at_swap = node.counters().control.ticks;
  ASSERT_TRUE(WaitUntil([&] { return node.counters().control.ticks > ticks_at_swap + 5; }));
  joined.reset();
  const RobotNodeCounters c = node.counters();
  EXPECT_EQ(c.control.swaps, 2u);
  EXPECT_EQ(c.weights_rejected, 3u);
  EXPECT_GE(c.control.max_swap_latency_ms, c.control.last_swap_latency_ms);
  EXPECT_GT(c.control.last_swap_latency_ms, 0.0);
}

// A socnav-robot child started by fork/exec; killed (SIGKILL) and reaped if still running when
// this goes.
class RobotProcess {
 public:
  explicit RobotProcess(const std::vector<std::string>& args) {
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(SOCNAV_ROBOT_BIN));
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~RobotProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      Wait();
    }
  }
  // Sends `signal` and returns the wait status once the child has exited.
  int Stop(int signal) {
    kill(pid_, signal);
    return Wait();
  }
  // Waits for the child to exit; its wait status.
  int Wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  pid_t pid_ = -1;
};

// Makes the run's weights keys in a fresh directory socnav_robot_<name>/ (as deploy/launch.sh
// does), names them in `cfg` (so a publisher made from it signs as the learner) and writes it
// there; returns the config's path.
std::string WriteConfig(config::Config* cfg, const std::string& name) {
  const std::string dir = test_support::FreshDir("robot", name);
  cfg->mutable_signing()->set_key_directory(test_support::MakeWeightsKeys(dir));
  std::string text;
  google::protobuf::TextFormat::PrintToString(*cfg, &text);
  const std::string path = dir + "/config.textproto";
  std::ofstream(path) << text;
  return path;
}

// The newest value of each robot stat published on `stats` so far, merged into `values`.
void TakeRobotStats(dds::Reader<wire::Stats>* stats, std::map<std::string, double>* values) {
  const auto loan = stats->TakeLoan();
  for (std::size_t i = 0; i < loan.size(); ++i) {
    if (!loan.valid(i) || std::string(loan[i].role) != "robot") continue;
    for (uint32_t k = 0; k < loan[i].values._length; ++k) {
      (*values)[loan[i].values._buffer[k].name] = loan[i].values._buffer[k].value;
    }
  }
}

TEST(SocnavRobotProcess, ReportsSwapsAndTheNewVersionAndStopsCleanlyOnSigterm) {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->set_rate_hz(20.0);
  cfg.mutable_dds()->set_receive_buffer_mb(2);
  const std::string path = WriteConfig(&cfg, "process");
  RobotProcess robot({"--config", path, "--domain", "146"});

  dds::Domain domain(TestOptions(146));
  dds::Participant learner(domain);
  common::weights::WeightsPublisher publisher(cfg, learner);
  dds::Topic<wire::Stats> stats_topic(learner);
  dds::Reader<wire::Stats> stats(learner, stats_topic, dds::qos::Stats());
  torch::manual_seed(1);
  const common::nn::PolicyActor net(cfg);
  publisher.Publish(net, 7);  // transient-local: the robot gets it whenever it joins

  std::map<std::string, double> values;
  const bool seen = WaitUntil(
      [&] {
        const auto loan = stats.TakeLoan();
        for (std::size_t i = 0; i < loan.size(); ++i) {
          if (!loan.valid(i) || std::string(loan[i].role) != "robot") continue;
          EXPECT_EQ(std::string(loan[i].process), "robot");
          values.clear();
          for (uint32_t k = 0; k < loan[i].values._length; ++k) {
            values[loan[i].values._buffer[k].name] = loan[i].values._buffer[k].value;
          }
        }
        return values["swaps"] >= 1 && values["policy_version"] == 7;
      },
      seconds(60));
  ASSERT_TRUE(seen) << "last stats: swaps " << values["swaps"] << ", policy_version "
                    << values["policy_version"];
  EXPECT_GT(values["ticks"], 0);
  EXPECT_EQ(values["weights_rejected"], 0);
  EXPECT_EQ(values.count("missed_deadlines"), 1u);
  EXPECT_EQ(values.count("last_swap_latency_ms"), 1u);
  EXPECT_EQ(values.count("max_swap_latency_ms"), 1u);

  const int status = robot.Stop(SIGTERM);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

// The default, non-secure cluster: weights are signed with the run's key all the same, so a stray
// publisher on the domain (no key, or a key of its own) cannot drive the robot.
TEST(SocnavRobotProcess, RejectsWeightsFromAStrayPublisherAndKeepsItsVersion) {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->set_rate_hz(10.0);  // the deployed robot's rate: no tick may be missed
  cfg.mutable_dds()->set_receive_buffer_mb(2);
  const std::string path = WriteConfig(&cfg, "stray");
  RobotProcess robot({"--config", path, "--domain", "147"});

  dds::Domain domain(TestOptions(147));
  dds::Participant participant(domain);
  dds::Topic<wire::Stats> stats_topic(participant);
  dds::Reader<wire::Stats> stats(participant, stats_topic, dds::qos::Stats());
  std::map<std::string, double> values;
  {
    common::weights::WeightsPublisher learner(cfg, participant);
    torch::manual_seed(1);
    learner.Publish(common::nn::PolicyActor(cfg), 7);
    ASSERT_TRUE(WaitUntil(
        [&] {
          TakeRobotStats(&stats, &values);
          return values["policy_version"] == 7;
        },
        seconds(60)))
        << "the run's own learner drives the robot: policy_version " << values["policy_version"];
  }

  config::Config unsigned_cfg = cfg;
  unsigned_cfg.mutable_signing()->clear_key_directory();
  config::Config foreign_cfg = cfg;
  foreign_cfg.mutable_signing()->set_key_directory(
      test_support::MakeWeightsKeys(test_support::FreshDir("robot", "stray-foreign")));
  common::weights::WeightsPublisher unsigned_stray(unsigned_cfg, participant);
  common::weights::WeightsPublisher foreign_stray(foreign_cfg, participant);
  ASSERT_TRUE(unsigned_stray.WaitForReaders(1, seconds(30)));
  ASSERT_TRUE(foreign_stray.WaitForReaders(1, seconds(30)));
  torch::manual_seed(2);
  const common::nn::PolicyActor stray_net(cfg);
  // One at a time, each seen rejected before the next (the robot keeps only the newest sample).
  const std::pair<common::weights::WeightsPublisher*, uint64_t> strays[] = {
      {&unsigned_stray, 8}, {&foreign_stray, 9}, {&unsigned_stray, 10}};
  double rejected = 0;
  for (const auto& [stray, version] : strays) {
    stray->Publish(stray_net, version);
    const bool seen = WaitUntil(
        [&] {
          TakeRobotStats(&stats, &values);
          return values["weights_rejected"] > rejected;
        },
        seconds(60));
    ASSERT_TRUE(seen) << "version " << version << ": weights_rejected "
                      << values["weights_rejected"] << ", policy_version "
                      << values["policy_version"];
    rejected = values["weights_rejected"];
  }
  const double ticks_before = values["ticks"];
  ASSERT_TRUE(WaitUntil(
      [&] {
        TakeRobotStats(&stats, &values);
        return values["ticks"] > ticks_before + 10;
      },
      seconds(60)))
      << "the robot keeps driving: ticks " << values["ticks"];
  EXPECT_EQ(values["weights_rejected"], 3);
  EXPECT_EQ(values["policy_version"], 7) << "the stray versions must not be swapped in";
  EXPECT_EQ(values["swaps"], 1);
  EXPECT_EQ(values["missed_deadlines"], 0);
  const int status = robot.Stop(SIGTERM);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

// Weights are signed on every run: without a key directory (and without allow_unsigned) the robot
// refuses to start, saying how to name one.
TEST(SocnavRobotProcess, ExitsTwoWithoutAWeightsKey) {
  const std::string dir = test_support::FreshDir("robot", "nokey");
  const std::string path = dir + "/nokey.textproto";
  std::ofstream(path) << "robot { rate_hz: 10 }\n";
  const auto [out, status] =
      test_support::RunCommand(std::string(SOCNAV_ROBOT_BIN) + " --config " + path);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(out.find("socnav-robot: bad config: signing.key_directory: no weights key named"),
            std::string::npos)
      << out;
}

TEST(SocnavRobotProcess, ABadConfigExitsTwoNamingIt) {
  const std::string dir = test_support::FreshDir("robot", "bad");
  const std::string path = dir + "/bad.textproto";
  std::ofstream(path) << "robot { rate_hz: 0 }\n";
  const auto [out, status] =
      test_support::RunCommand(std::string(SOCNAV_ROBOT_BIN) + " --config " + path);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(out.find("socnav-robot: bad config:"), std::string::npos) << out;
  EXPECT_NE(out.find("rate_hz"), std::string::npos) << out;
}

// A learner checkpoint's layout: the actor beside other networks, its own architecture id.
std::string WriteCheckpointLike(const config::Config& cfg, const std::string& path,
                                uint64_t version, uint64_t seed) {
  torch::manual_seed(seed);
  const common::nn::PolicyActor actor(cfg);
  const common::nn::PolicyCritic critic(cfg);
  std::vector<bundle::Entry> entries;
  entries.push_back(common::weights::ModuleEntry(common::weights::kActorEntry, actor));
  entries.push_back(common::weights::ModuleEntry("critic1", critic));
  common::weights::WriteBundleFile(
      common::weights::MakeBundle("learner-checkpoint/test", 42, version, std::move(entries)),
      path);
  return path;
}

TEST(ReadCheckpointPolicy, RestoresTheActorEntryWithItsVersionAndNamesAnUnfitFile) {
  const config::Config cfg = testing::SmallConfig();
  const std::string dir = test_support::FreshDir("robot", "checkpoint_policy");
  const std::string path = WriteCheckpointLike(cfg, dir + "/best.bundle", 9, 5);
  const CheckpointPolicy policy = ReadCheckpointPolicy(cfg, path);
  EXPECT_EQ(policy.version, 9u);
  torch::manual_seed(5);
  const common::nn::PolicyActor expected(cfg);
  const auto got = policy.actor->named_parameters(), want = expected.named_parameters();
  ASSERT_EQ(got.size(), want.size());
  for (const auto& p : want) {
    EXPECT_TRUE(torch::equal(got[p.key()], p.value())) << p.key();
  }

  config::Config wide = cfg;
  wide.mutable_policy()->set_head_hidden(24);
  try {
    ReadCheckpointPolicy(wide, path);
    FAIL() << "a checkpoint of other networks loaded";
  } catch (const common::weights::BundleError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("entry \"actor\""), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadCheckpointPolicy(cfg, dir + "/none.bundle"), common::weights::BundleError);
}

TEST(RobotNode, StartsOnTheInitialPolicyBeforeAnyWeightsArrive) {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->set_rate_hz(100.0);
  const std::string dir = test_support::FreshDir("robot", "initial_policy");
  CheckpointPolicy policy =
      ReadCheckpointPolicy(cfg, WriteCheckpointLike(cfg, dir + "/best.bundle", 7, 3));
  RobotNodeOptions options;
  options.initial_policy = std::move(policy.actor);
  options.initial_version = policy.version;
  dds::Domain domain(TestOptions(148));
  RobotNode node(cfg, std::make_unique<SimRobotDriver>(cfg, 3), domain, std::move(options));
  std::atomic<bool> stop{false};
  std::thread control([&] { node.Run(stop, std::chrono::nanoseconds(0)); });
  const bool in_charge = WaitUntil([&] { return node.counters().control.policy_version == 7; });
  stop = true;
  control.join();
  ASSERT_TRUE(in_charge) << "policy version " << node.counters().control.policy_version;
  EXPECT_EQ(node.counters().control.swaps, 1u);
}

TEST(SocnavRobotProcess, AnUnusableCheckpointExitsOneNamingIt) {
  const std::string dir = test_support::FreshDir("robot", "bad_checkpoint");
  const std::string path = dir + "/robot.textproto";
  std::ofstream(path) << "robot { rate_hz: 10 } signing { allow_unsigned: true }\n";
  const auto [out, status] =
      test_support::RunCommand(std::string(SOCNAV_ROBOT_BIN) + " --config " + path +
                               " --domain 149 --run-dir " + dir + " --checkpoint best");
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1) << out;
  EXPECT_NE(out.find(dir + "/checkpoints/best.bundle"), std::string::npos) << out;
}

}  // namespace
}  // namespace socnav::actors
