// socnav-robot: a fixed-rate control loop (robot.rate_hz) driving a sim-backed robot with the
// newest policy weights, hot-swapped between ticks; stats over DDS. Stops cleanly on SIGINT /
// SIGTERM. Exit codes: 0 clean stop, 1 runtime failure, 2 bad config or arguments, 3 no DDS
// domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "actors/actor_loop.h"
#include "actors/robot_node.h"
#include "actors/robot_sim_driver.h"
#include "common/compute.h"
#include "common/config_loader.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"

namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) { g_stop = true; }

// The stream id of the simulated world's seed.
constexpr uint32_t kRobotWorldStream = 0xfffffffdu;

}  // namespace

int main(int argc, char** argv) {
  namespace actors = socnav::actors;
  namespace dds = socnav::common::dds;

  CLI::App app{"socnav-robot: fixed-rate control loop that hot-swaps policy weights"};
  std::string config_path;
  std::string run_dir;
  int64_t domain_id = -1;
  double duration_s = 0.0;
  app.add_option("--config", config_path, "config file (protobuf text format)")->required();
  app.add_option("--run-dir", run_dir,
                 "run directory (taken for a uniform command line; the robot writes no files)");
  app.add_option("--domain", domain_id, "DDS domain id (overrides dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--duration-s", duration_s, "seconds to run; 0: until SIGINT/SIGTERM")
      ->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }

  socnav::config::Config cfg;
  try {
    cfg = socnav::common::LoadConfig(config_path);
    socnav::common::ApplyComputeConfig(cfg.compute());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-robot: bad config: %s\n", e.what());
    return 2;
  }
  if (domain_id >= 0) cfg.mutable_dds()->set_domain_id(static_cast<uint32_t>(domain_id));

  std::unique_ptr<dds::Domain> domain;
  try {
    domain = dds::OpenDomain(cfg.dds());
  } catch (const dds::DomainStartupError& e) {
    std::fprintf(stderr, "socnav-robot: %s\n", e.what());
    return 3;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    auto driver = std::make_unique<actors::SimRobotDriver>(
        cfg, actors::DeriveSeed(cfg.run().seed(), 0, kRobotWorldStream));
    actors::RobotNode node(cfg, std::move(driver), *domain);
    spdlog::info("robot: {} Hz on DDS domain {}; standing still until weights arrive",
                 cfg.robot().rate_hz(), domain->id());
    node.Run(g_stop, std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::duration<double>(duration_s)));
    const actors::RobotNodeCounters c = node.counters();
    spdlog::info(
        "robot: stopped after {} ticks ({} missed deadlines, longest {:.1f} ms), {} episodes, "
        "{} swaps, policy version {}, {} blobs rejected",
        c.control.ticks, c.missed_deadlines, c.max_tick_ms, c.control.episodes, c.control.swaps,
        c.control.policy_version, c.weights_rejected);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-robot: %s\n", e.what());
    return 1;
  }
  return 0;
}
