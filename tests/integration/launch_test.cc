// deploy/launch.sh over the built binaries (SOCNAV_BUILD_DIR), on domains 60-63 with the smoke
// config: a timed run writes the run directory, a kill -9'd actor is restarted, a replay that
// cannot start fails the launch naming it, SIGTERM leaves none of its children running, and
// --method writes a config that merges each of the paper's methods over the base preset.

#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/config_loader.h"
#include "tests/integration/process_util.h"

namespace socnav::integration {
namespace {

using std::chrono::seconds;

// The "<process> <pid>" lines of run_dir/pids, in order.
std::vector<std::pair<std::string, pid_t>> ReadPids(const std::string& run_dir) {
  std::vector<std::pair<std::string, pid_t>> pids;
  std::ifstream in(run_dir + "/pids");
  std::string name;
  pid_t pid = 0;
  while (in >> name >> pid) pids.emplace_back(name, pid);
  return pids;
}

// The PIDs `name` was started with, in order.
std::vector<pid_t> PidsOf(const std::string& run_dir, const std::string& name) {
  std::vector<pid_t> out;
  for (const auto& [n, pid] : ReadPids(run_dir)) {
    if (n == name) out.push_back(pid);
  }
  return out;
}

// A launch.sh child whose output goes to dir/launch.out; on destruction it and every process in
// the run's pids file still running are SIGKILLed (they are this test's processes).
class Launch {
 public:
  Launch(const std::string& dir, const std::string& run_dir, uint32_t domain,
         const std::vector<std::string>& extra)
      : run_dir_(run_dir),
        output_(dir + "/launch.out"),
        child_(Args(dir, run_dir, domain, extra), output_) {}
  ~Launch() {
    child_.Signal(SIGKILL);
    child_.Wait();
    for (const auto& [name, pid] : ReadPids(run_dir_)) {
      if (name != "launch" && Alive(pid)) kill(pid, SIGKILL);
    }
  }

  ChildProcess& child() { return child_; }
  std::string output() const { return ReadFile(output_); }

 private:
  static std::vector<std::string> Args(const std::string& dir, const std::string& run_dir,
                                       uint32_t domain, const std::vector<std::string>& extra) {
    std::vector<std::string> args = {std::string(SOCNAV_SOURCE_DIR) + "/deploy/launch.sh",
                                     "--config",
                                     WriteSmokeConfig(dir),
                                     "--build-dir",
                                     SOCNAV_BUILD_DIR,
                                     "--run-dir",
                                     run_dir,
                                     "--domain",
                                     std::to_string(domain),
                                     "--actors",
                                     "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  std::string run_dir_;
  std::string output_;
  ChildProcess child_;
};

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

  EXPECT_EQ(ReadFile(run_dir + "/config.textproto"), ReadFile(dir + "/smoke.textproto"));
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

TEST(Launch, KilledActorIsRestarted) {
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
