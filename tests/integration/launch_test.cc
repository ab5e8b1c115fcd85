// deploy/launch.sh over the built binaries (SOCNAV_BUILD_DIR), on domains 60-63, 65, 66 and 68
// with the smoke config: a timed run writes the run directory, a kill -9'd actor is restarted, a
// SIGSTOPped one is shown STALE and restarted, so are a kill -9'd learner (from its checkpoint)
// and replay, a relaunch continues the run, a --secure cluster trains under DDS Security, a
// replay that cannot start fails the launch naming it, SIGTERM leaves none of its children
// running, and --method writes a config that merges each of the paper's methods over the base
// preset.

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/config_loader.h"
#include "tests/integration/launch_util.h"
#include "tests/integration/process_util.h"

namespace socnav::integration {
namespace {

using std::chrono::seconds;

// Whether every process of a 2-actor cluster has been started, both actors are stepping (their
// signal handlers are in place) and the monitor has written stats rows.
bool ClusterUp(const std::string& run_dir) {
  for (const char* name : {"replay", "monitor", "actor-0", "actor-1"}) {
    if (PidsOf(run_dir, name).empty()) return false;
  }
  for (const std::string actor : {"actor-0", "actor-1"}) {
    const std::string log = ReadFile(run_dir + "/logs/" + actor + ".log");
    if (log.find(actor + ": 2 worlds") == std::string::npos) return false;
  }
  return ReadFile(run_dir + "/monitor.csv").find("replay") != std::string::npos;
}

TEST(Launch, TimedRunWritesTheRunDirectory) {
  const std::string dir = FreshDir("integration", "launch_timed");
  const std::string run_dir = dir + "/run";
  Launch launch(dir, run_dir, 60, {"--duration-s", "3", "--no-monitor"});
  const std::optional<int> status = launch.child().Wait();
  ASSERT_EQ(ExitCode(status), 0) << launch.output();

  // The config as given, plus the run's own weights keys: weights are signed on every run.
  EXPECT_EQ(ReadFile(run_dir + "/config.textproto"),
            ReadFile(dir + "/smoke.textproto") +
                "\n# socnav-overlay: weights signed with the run's keys (launch.sh)\n"
                "signing { key_directory: \"" +
                run_dir + "/keys\" }\n");
  namespace fs = std::filesystem;
  EXPECT_EQ(fs::status(run_dir + "/keys/learner/weights-key.pem").permissions(),
            fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(fs::status(run_dir + "/keys/modelserver/checkpoint-key.pem").permissions(),
            fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_TRUE(fs::exists(run_dir + "/keys/weights-pub.pem"));
  const std::string config = " --config " + run_dir + "/config.textproto ";
  EXPECT_NE(ReadFile(run_dir + "/logs/replay.log").find("serving on DDS domain 60"),
            std::string::npos);
  for (const char* actor : {"0", "1"}) {
    const std::string log = ReadFile(run_dir + "/logs/actor-" + actor + ".log");
    EXPECT_NE(log.find("socnav-actor" + config + "--actor-id " + actor + " --domain 60"),
              std::string::npos)
        << log;
  }
  const std::string monitor = ReadFile(run_dir + "/logs/monitor.log");
  EXPECT_NE(monitor.find("socnav-monitor" + config + "--run-dir " + run_dir + " --domain 60"),
            std::string::npos)
      << monitor;
  EXPECT_NE(ReadFile(run_dir + "/logs/launch.log").find("cluster stopped (--duration-s 3 reached)"),
            std::string::npos);
  // The monitor's CSVs (their header at least: how many rows a few seconds give depends on load).
  EXPECT_EQ(ReadFile(run_dir + "/monitor.csv").rfind("time", 0), 0u);
  EXPECT_TRUE(std::filesystem::exists(run_dir + "/episodes.csv"));
  EXPECT_TRUE(std::filesystem::is_directory(run_dir + "/replay"));
  EXPECT_EQ(ReadPids(run_dir).size(), 5u);  // launch, replay, monitor, actor-0, actor-1
}

TEST(Launch, KilledActorIsRestartedAndReportsItsRestart) {
  const std::string dir = FreshDir("integration", "launch_restart");
  const std::string run_dir = dir + "/run";
  Launch launch(dir, run_dir, 61, {"--max-restarts", "2"});
  ASSERT_TRUE(WaitUntil([&] { return ClusterUp(run_dir); })) << launch.output();
  const pid_t first = PidsOf(run_dir, "actor-1").at(0);
  ASSERT_EQ(kill(first, SIGKILL), 0);

  ASSERT_TRUE(WaitUntil([&] { return PidsOf(run_dir, "actor-1").size() == 2; })) << launch.output();
  const pid_t second = PidsOf(run_dir, "actor-1").at(1);
  EXPECT_NE(second, first);
  EXPECT_TRUE(Alive(second));
  EXPECT_FALSE(Alive(first));
  EXPECT_NE(ReadFile(run_dir + "/logs/launch.log")
                .find("actor-1 (pid " + std::to_string(first) +
                      ") died: killed by signal 9; restart 1/2"),
            std::string::npos)
      << launch.output();
  EXPECT_TRUE(WaitUntil([&] {
    const std::string log = ReadFile(run_dir + "/logs/actor-1.log");
    return log.find("actor-1: 2 worlds") != log.rfind("actor-1: 2 worlds");  // started twice
  })) << ReadFile(run_dir + "/logs/actor-1.log");
  EXPECT_EQ(PidsOf(run_dir, "actor-0").size(), 1u);
  // The restarted actor reports its restart (the monitor's RESTARTS column); the other none.
  EXPECT_TRUE(WaitUntil([&] {
    return ReadFile(run_dir + "/monitor.csv").find(",actor-1,actor,restarts,1\n") !=
           std::string::npos;
  })) << ReadFile(run_dir + "/logs/monitor.log");
  const std::string csv = ReadFile(run_dir + "/monitor.csv");
  EXPECT_NE(csv.find(",actor-0,actor,restarts,0\n"), std::string::npos);
  EXPECT_EQ(csv.find(",actor-0,actor,restarts,1\n"), std::string::npos);

  launch.child().Signal(SIGTERM);
  EXPECT_EQ(ExitCode(launch.child().Wait()), 0) << launch.output();
}

TEST(Launch, AStoppedActorIsShownStaleAndRestartedAfterTheHangTimeout) {
  const std::string dir = FreshDir("integration", "launch_hang");
  const std::string run_dir = dir + "/run";
  Launch launch(dir, run_dir, 68, {"--hang-timeout-s", "3"});
  ASSERT_TRUE(WaitUntil([&] { return ClusterUp(run_dir); })) << launch.output();
  ASSERT_TRUE(WaitUntil([&] {  // the monitor has seen it publish
    return ReadFile(run_dir + "/liveness").find("\nactor-1 ") != std::string::npos;
  })) << ReadFile(run_dir + "/liveness");
  const pid_t stopped = PidsOf(run_dir, "actor-1").at(0);
  ASSERT_EQ(kill(stopped, SIGSTOP), 0);  // hung: alive, silent
  ASSERT_TRUE(WaitUntil([&] { return PidsOf(run_dir, "actor-1").size() == 2; }, seconds(60)))
      << launch.output();
  const std::string log = ReadFile(run_dir + "/logs/launch.log");
  EXPECT_NE(log.find("actor-1 (pid " + std::to_string(stopped) + ") hung: no stats for "),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("actor-1 (pid " + std::to_string(stopped) + ") died: killed by signal 9"),
            std::string::npos)
      << log;
  EXPECT_FALSE(Alive(stopped));
  EXPECT_NE(ReadFile(run_dir + "/logs/monitor.log").find(" STALE "), std::string::npos);
  EXPECT_EQ(PidsOf(run_dir, "actor-0").size(), 1u);  // the running one is left alone
  launch.child().Signal(SIGTERM);
  EXPECT_EQ(ExitCode(launch.child().Wait()), 0) << launch.output();
}

// Small maps, networks and batches for the tests that train: the smoke world's default networks
// on full-size maps take seconds per update under the sanitizers, more on a loaded machine.
constexpr char kSmallNetworks[] =
    "map { rows: 20 cols: 40 resolution_m: 0.2 frames: 4 dilation_px: 1 }\n"
    "policy { conv_channels: [4, 8] trunk_hidden: 32 embed: 8 head_hidden: 16 }\n"
    "td3 { batch_size: 8 }\n";

TEST(Launch, KilledLearnerAndReplayAreRestartedAndARelaunchContinuesTheRun) {
  const std::string dir = FreshDir("integration", "launch_supervise");
  const std::string run_dir = dir + "/run";
  const std::string learner_log = run_dir + "/logs/learner.log";
  const std::string fast_checkpoints =
      std::string(kSmallNetworks) +
      "learner { publish_every: 5 checkpoint_every: 10 }\nreplay { min_size_to_sample: 64 }\n"
      "mbpo { real_ratio: 1.0 }\n";  // model-free: no waits for imagined data
  {
    Launch launch(dir, run_dir, 65, {"--learner", "--max-restarts", "2"}, fast_checkpoints);
    ASSERT_TRUE(WaitUntil([&] { return ClusterUp(run_dir); })) << launch.output();
    const auto checkpoint = [&] {
      std::error_code ec;  // the learner removes old checkpoints meanwhile
      for (auto it = std::filesystem::directory_iterator(run_dir + "/checkpoints", ec);
           !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.rfind("ckpt-", 0) == 0 && it->path().extension() == ".bundle") return true;
      }
      return false;
    };
    ASSERT_TRUE(WaitUntil(checkpoint, seconds(120)))
        << ReadFile(learner_log) << ReadFile(run_dir + "/logs/replay.log") << launch.output();

    ASSERT_EQ(kill(PidsOf(run_dir, "learner").at(0), SIGKILL), 0);
    ASSERT_TRUE(
        WaitUntil([&] { return Count(ReadFile(learner_log), "resumed from") == 1; }, seconds(60)))
        << ReadFile(learner_log) << launch.output();
    EXPECT_EQ(PidsOf(run_dir, "learner").size(), 2u);

    // The replay too: it recovers its log and serves again; nothing else is restarted.
    ASSERT_EQ(kill(PidsOf(run_dir, "replay").at(0), SIGKILL), 0);
    ASSERT_TRUE(WaitUntil([&] {
      return Count(ReadFile(run_dir + "/logs/replay.log"), "serving on DDS domain") == 2;
    })) << launch.output();
    EXPECT_EQ(PidsOf(run_dir, "actor-0").size(), 1u);
    EXPECT_EQ(PidsOf(run_dir, "learner").size(), 2u);

    launch.child().Signal(SIGTERM);
    EXPECT_EQ(ExitCode(launch.child().Wait()), 0) << launch.output();
  }
  // Launching again on the same run directory continues it: the learner resumes once more.
  Launch again(dir, run_dir, 65, {"--learner"}, fast_checkpoints, "launch-again.out");
  ASSERT_TRUE(
      WaitUntil([&] { return Count(ReadFile(learner_log), "resumed from") == 2; }, seconds(60)))
      << ReadFile(learner_log) << again.output();
  again.child().Signal(SIGTERM);
  EXPECT_EQ(ExitCode(again.child().Wait()), 0) << again.output();
}

TEST(Launch, SecureClusterTrainsAndItsWeightsReachActorsAndTheRobot) {
  const std::string dir = FreshDir("integration", "launch_secure");
  const std::string run_dir = dir + "/run";
  Launch launch(dir, run_dir, 66, {"--secure", "--learner", "--robot"},
                std::string(kSmallNetworks) +
                    "learner { publish_every: 5 }\nreplay { min_size_to_sample: 64 }\n");
  // Every role at work under its permissions: the monitor reads stats, the actors' transitions
  // are stored and sampled (the learner publishes a trained version), weights reach everyone.
  ASSERT_TRUE(WaitUntil([&] { return ClusterUp(run_dir); }, seconds(120))) << launch.output();
  ASSERT_TRUE(WaitUntil(
      [&] {
        return ReadFile(run_dir + "/logs/actor-0.log").find("running policy version 2") !=
               std::string::npos;
      },
      seconds(120)))
      << ReadFile(run_dir + "/logs/learner.log") << launch.output();
  EXPECT_TRUE(WaitUntil([&] {
    return ReadFile(run_dir + "/logs/robot.log").find("in charge") != std::string::npos;
  })) << ReadFile(run_dir + "/logs/robot.log");
  EXPECT_NE(ReadFile(run_dir + "/config.textproto")
                .find("security { directory: \"" + run_dir + "/identities\" }"),
            std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(run_dir + "/identities/learner/permissions.p7s"));
  launch.child().Signal(SIGTERM);
  EXPECT_EQ(ExitCode(launch.child().Wait()), 0) << launch.output();
}

TEST(Launch, ReplayThatCannotStartFailsTheLaunchNamingIt) {
  const std::string dir = FreshDir("integration", "launch_no_replay");
  const std::string run_dir = dir + "/run";
  std::filesystem::create_directories(run_dir);
  std::ofstream(run_dir + "/replay") << "a file where the replay's log directory should be\n";
  Launch launch(dir, run_dir, 62, {"--no-monitor"});
  const std::optional<int> status = launch.child().Wait();
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(ExitCode(status), 1);
  const std::string out = launch.output();
  EXPECT_NE(out.find("FAILED: replay could not start (exit status 1)"), std::string::npos) << out;
  EXPECT_NE(out.find("cluster stopped because replay failed"), std::string::npos) << out;
  // Nothing but the replay was started.
  const auto pids = ReadPids(run_dir);
  ASSERT_EQ(pids.size(), 2u);
  EXPECT_EQ(pids[1].first, "replay");
}

TEST(Launch, SigtermStopsEveryChild) {
  const std::string dir = FreshDir("integration", "launch_sigterm");
  const std::string run_dir = dir + "/run";
  Launch launch(dir, run_dir, 63, {"--no-monitor"});
  ASSERT_TRUE(WaitUntil([&] { return ClusterUp(run_dir); })) << launch.output();

  launch.child().Signal(SIGTERM);
  EXPECT_EQ(ExitCode(launch.child().Wait()), 0) << launch.output();
  const auto pids = ReadPids(run_dir);
  EXPECT_EQ(pids.size(), 5u);
  for (const auto& [name, pid] : pids) EXPECT_FALSE(Alive(pid)) << name << " " << pid;
  const std::string log = ReadFile(run_dir + "/logs/launch.log");
  for (const auto& [name, pid] : pids) {
    if (name == "launch") continue;
    EXPECT_NE(log.find(name + " (pid " + std::to_string(pid) + ") stopped: exit status 0"),
              std::string::npos)
        << log;
  }
  EXPECT_NE(log.find("cluster stopped (SIGTERM)"), std::string::npos) << log;
}

// What a method must set on top of its base preset.
struct MethodExpectation {
  std::string method;
  config::EncoderKind kind;
  double real_ratio;          // < 0: the base preset's
  uint32_t updates_per_step;  // 0: the base preset's
  bool modelserver;
};

TEST(Launch, MethodsMergeOverTheBasePresetAndModelFreeOnesRunNoModelServer) {
  const std::vector<MethodExpectation> methods = {
      {"ours", config::OBSTACLE_MAP, -1.0, 0, true},
      {"ours-wo-1", config::OBSTACLE_MAP, 1.0, 1, false},
      {"ours-wo-20", config::OBSTACLE_MAP, 1.0, 20, false},
      {"fdmca", config::RAW_SCANS, 1.0, 0, false},
      {"mnds", config::ANGLE_RANGE, 1.0, 0, false}};
  const std::string dir = FreshDir("integration", "launch_methods");
  // quickstart sets mbpo and paper sets encoder: the method's settings must win over both.
  for (const char* base : {"quickstart", "paper"}) {
    const std::string base_path =
        std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/" + base + ".textproto";
    const config::Config base_cfg = common::LoadConfig(base_path);
    for (const MethodExpectation& m : methods) {
      const std::string run_dir = dir + "/" + base + "-" + m.method;
      const std::string out = dir + "/" + base + "-" + m.method + ".out";
      ChildProcess launch(
          {std::string(SOCNAV_SOURCE_DIR) + "/deploy/launch.sh", "--config", base_path, "--method",
           m.method, "--all", "--dry-run", "--run-dir", run_dir, "--build-dir", SOCNAV_BUILD_DIR},
          out);
      ASSERT_EQ(ExitCode(launch.Wait()), 0) << ReadFile(out);
      const std::string path = run_dir + "/config.textproto";
      EXPECT_EQ(ReadFile(path).rfind(ReadFile(base_path), 0), 0u) << "the base text comes first";
      config::Config cfg;
      ASSERT_NO_THROW(cfg = common::LoadConfig(path)) << ReadFile(path);
      const std::string what = std::string(base) + " + " + m.method;
      EXPECT_EQ(cfg.encoder().kind(), m.kind) << what;
      EXPECT_DOUBLE_EQ(cfg.mbpo().real_ratio(),
                       m.real_ratio < 0 ? base_cfg.mbpo().real_ratio() : m.real_ratio)
          << what;
      if (m.modelserver) {
        EXPECT_LT(cfg.mbpo().real_ratio(), 1.0) << what << ": model-based";
      }
      EXPECT_EQ(cfg.mbpo().updates_per_step(),
                m.updates_per_step > 0 ? m.updates_per_step : base_cfg.mbpo().updates_per_step())
          << what;
      if (m.kind == config::RAW_SCANS) {
        EXPECT_EQ(cfg.encoder().raw_frames(), 3u) << what;
      }
      // The base's other settings survive the merge.
      EXPECT_EQ(cfg.run().name(), base_cfg.run().name()) << what;
      EXPECT_EQ(cfg.mbpo().warmup_steps(), base_cfg.mbpo().warmup_steps()) << what;
      EXPECT_EQ(cfg.map().frames(), base_cfg.map().frames()) << what;
      const std::string printed = ReadFile(out);
      const std::size_t line = printed.find("would start ");
      ASSERT_NE(line, std::string::npos) << printed;
      const std::string started = printed.substr(line, printed.find('\n', line) - line);
      EXPECT_NE(started.find(" learner "), std::string::npos) << started;
      EXPECT_EQ(started.find("modelserver") != std::string::npos, m.modelserver) << started;
    }
  }
}

TEST(Launch, AConfigWithPeersRunsWithDdsSecurityUnlessToldInsecure) {
  const std::string dir = FreshDir("integration", "launch_peers");
  const std::string config = dir + "/peers.textproto";
  {
    std::ofstream out(config);
    out << ReadFile(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/smoke.textproto")
        << "\n# socnav-overlay: another host\ndds { peers: \"127.0.0.2\" }\n";
  }
  const auto dry_run = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> args = {std::string(SOCNAV_SOURCE_DIR) + "/deploy/launch.sh",
                                     "--config",
                                     config,
                                     "--dry-run",
                                     "--run-dir",
                                     dir + "/" + name,
                                     "--build-dir",
                                     SOCNAV_BUILD_DIR};
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess launch(args, dir + "/" + name + ".out");
    EXPECT_EQ(ExitCode(launch.Wait()), 0) << ReadFile(dir + "/" + name + ".out");
    return common::LoadConfig(dir + "/" + name + "/config.textproto");
  };
  const config::Config secured = dry_run("secure", {});
  EXPECT_EQ(secured.dds().security().directory(), dir + "/secure/identities");
  EXPECT_TRUE(std::filesystem::exists(dir + "/secure/identities/ca.pem"));
  EXPECT_NE(ReadFile(dir + "/secure.out").find("dds.peers names other hosts: DDS Security on"),
            std::string::npos)
      << ReadFile(dir + "/secure.out");
  EXPECT_TRUE(secured.signing().key_directory().empty())
      << "DDS Security's identities hold the keys";
  const config::Config insecure = dry_run("insecure", {"--insecure"});
  EXPECT_TRUE(insecure.dds().security().directory().empty());
  EXPECT_EQ(insecure.signing().key_directory(), dir + "/insecure/keys") << "signed all the same";
}

TEST(Launch, AnUnknownMethodIsAUsageError) {
  const std::string dir = FreshDir("integration", "launch_bad_method");
  ChildProcess launch({std::string(SOCNAV_SOURCE_DIR) + "/deploy/launch.sh", "--method", "sac",
                       "--dry-run", "--run-dir", dir + "/run"},
                      dir + "/out");
  EXPECT_EQ(ExitCode(launch.Wait()), 2);
  EXPECT_NE(ReadFile(dir + "/out").find("unknown --method 'sac' (one of: fdmca mnds ours"),
            std::string::npos)
      << ReadFile(dir + "/out");
  EXPECT_FALSE(std::filesystem::exists(dir + "/run"));
}

}  // namespace
}  // namespace socnav::integration
