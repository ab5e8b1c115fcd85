// socnav-robot: a fixed-rate control loop (robot.rate_hz) driving a sim-backed robot or a ROS 2
// robot (robot.driver, or --driver SIM|ROS2) with the newest policy weights, hot-swapped between
// ticks; stats over DDS. With --checkpoint it starts on a checkpoint's actor (`best`: the run's
// best.bundle, <run dir>/<learner.checkpoint_dir>/best.bundle) until newer weights arrive. Stops
// cleanly on SIGINT / SIGTERM. Exit codes: 0 clean stop, 1 runtime failure (an unusable
// checkpoint too), 2 bad config or arguments (a bad ROS_DOMAIN_ID too), 3 no DDS domain (socnav's
// or ROS 2's).

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "actors/actor_loop.h"
#include "actors/robot_node.h"
#include "actors/robot_sim_driver.h"
#include "actors/ros2_driver.h"
#include "actors/ros2_driver_config.h"
#include "common/build_info.h"
#include "common/dds/open_domain.h"
#include "common/names.h"
#include "common/nn/compute.h"
#include "common/process/process_main.h"
#include "common/weights/weights_signature.h"

namespace {

namespace actors = socnav::actors;
using socnav::config::RobotConfig;

// The stream id of the simulated world's seed.
constexpr uint32_t kRobotWorldStream = 0xfffffffdu;

// The driver cfg.robot().driver() names; the ROS 2 one joins its domain (ROS_DOMAIN_ID first).
std::unique_ptr<actors::RobotDriver> MakeDriver(const socnav::config::Config& cfg,
                                                const socnav::common::dds::Domain& domain) {
  if (cfg.robot().driver() == RobotConfig::ROS2) {
    return std::make_unique<actors::Ros2RobotDriver>(
        cfg, actors::Ros2DomainId(cfg, std::getenv("ROS_DOMAIN_ID")), domain);
  }
  return std::make_unique<actors::SimRobotDriver>(
      cfg, actors::DeriveSeed(cfg.run().seed(), 0, kRobotWorldStream));
}

// The file --checkpoint names: "best" is the learner's best.bundle in the checkpoint folder
// (learner.checkpoint_dir, under `run_dir` unless absolute), anything else the path as given.
std::string CheckpointPath(const socnav::config::Config& cfg, const std::string& run_dir,
                           const std::string& checkpoint) {
  if (checkpoint != "best") return checkpoint;
  std::filesystem::path dir(cfg.learner().checkpoint_dir());
  if (!dir.is_absolute()) dir = std::filesystem::path(run_dir) / dir;
  return (dir / socnav::common::kBestCheckpointFile).string();
}

}  // namespace

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace process = socnav::common::process;
  const std::string name = "socnav-robot";
  const std::string malloc_tuning = process::TuneMalloc();

  CLI::App app{"socnav-robot: fixed-rate control loop that hot-swaps policy weights"};
  process::CommonOptions options;
  process::AddCommonOptions(&app, &options,
                            "run directory (where --checkpoint best is found; the robot writes "
                            "no files)");
  std::string driver_name;  // empty: robot.driver
  app.add_option("--driver", driver_name, "what the loop drives (overrides robot.driver)")
      ->check(CLI::IsMember({"SIM", "ROS2"}));
  std::string checkpoint;  // empty: standing still until weights arrive
  app.add_option("--checkpoint", checkpoint,
                 "start on this checkpoint's actor until newer weights arrive (best: the run's "
                 "best.bundle)");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;
  const auto driver_of = [&](const socnav::config::Config& c) {
    RobotConfig::Driver driver = c.robot().driver();
    if (!driver_name.empty()) RobotConfig::Driver_Parse(driver_name, &driver);
    return driver;
  };
  std::optional<socnav::config::Config> cfg =
      process::LoadProcessConfig(name, &options, [&](const socnav::config::Config& c) {
        socnav::common::nn::ApplyComputeConfig(c.compute());
        actors::CheckRos2DriverConfig(c, driver_of(c), std::getenv("ROS_DOMAIN_ID"));
        socnav::common::weights::RequireWeightsKeys(c);  // after the specific checks
      });
  if (!cfg) return process::kExitBadConfig;
  cfg->mutable_robot()->set_driver(driver_of(*cfg));
  const std::unique_ptr<dds::Domain> domain = process::OpenProcessDomain(name, *cfg);
  if (!domain) return process::kExitNoDomain;
  const process::StopCondition stop(options.duration_s);

  return process::RunReportingFailure(name, [&] {
    std::unique_ptr<actors::RobotDriver> driver;
    try {
      driver = MakeDriver(*cfg, *domain);
    } catch (const dds::DomainStartupError& e) {
      std::fprintf(stderr, "%s: ROS 2: %s\n", name.c_str(), e.what());
      return process::kExitNoDomain;
    }
    actors::RobotNodeOptions node_options;
    std::string start_policy = "standing still";
    if (!checkpoint.empty()) {
      const std::string path = CheckpointPath(*cfg, options.run_dir, checkpoint);
      actors::CheckpointPolicy policy = actors::ReadCheckpointPolicy(*cfg, path);
      node_options.initial_policy = std::move(policy.actor);
      node_options.initial_version = policy.version;
      start_policy = fmt::format("on {} (policy version {})", path, policy.version);
    }
    actors::RobotNode node(*cfg, std::move(driver), *domain, std::move(node_options));
    spdlog::info("{}", socnav::common::BuildInfoLine(name));
    spdlog::info("{}", malloc_tuning);
    spdlog::info("robot: {} Hz on DDS domain {}; {} until weights arrive", cfg->robot().rate_hz(),
                 domain->id(), start_policy);
    node.Run(stop.signal_flag(), stop.duration());
    const actors::RobotNodeCounters c = node.counters();
    spdlog::info(
        "robot: stopped after {} ticks ({} missed deadlines, longest {:.1f} ms; worst sense "
        "{:.2f} ms, policy {:.2f} ms, actuate {:.2f} ms, wake-up {:.2f} ms late), {} episodes, "
        "{} swaps, policy version {}, {} blobs rejected",
        c.control.ticks, c.missed_deadlines, c.max_tick_ms, c.control.max_sense_ms,
        c.control.max_policy_ms, c.control.max_actuate_ms, c.max_wake_late_ms, c.control.episodes,
        c.control.swaps, c.control.policy_version, c.weights_rejected);
    return process::kExitOk;
  });
}
