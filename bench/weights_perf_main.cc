// socnav_weights_perf: two processes that measure the PolicyWeights broadcast at the config's
// real blob size for bench/weights_broadcast.sh (timestamps are CLOCK_MONOTONIC nanoseconds,
// shared by the processes of one host).
//   socnav_weights_perf xml   --config C --domain D      the Cyclone XML our processes use
//                                                          (without DDS Security: for ddsperf)
//   socnav_weights_perf robot --config C --domain D --rate-hz R -s SECS
//       a RobotNode on the sim driver; "swap VERSION RECEIVED_NS SWAPPED_NS" per swap, then
//       "ticks N", "missed_deadlines N", "max_tick_ms X", "swaps N", "rejected N", then the mean
//       milliseconds per tick of each phase ("sense_ms", "policy_ms", "actuate_ms"), each
//       phase's worst tick ("max_sense_ms", "max_policy_ms", "max_actuate_ms"), the latest
//       wake-up ("max_wake_late_ms") and "realtime 0|1", "memory_locked 0|1"
//   socnav_weights_perf pub   --config C --domain D --count N --period-s P
//       waits for a weights reader, then publishes versions 1..N every P seconds;
//       "publish VERSION NS BYTES" per version (NS taken before serializing)
// With dds.security in the config, robot runs as the robot role and pub as the learner.
#include <torch/torch.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "actors/robot_node.h"
#include "actors/robot_sim_driver.h"
#include "common/build_info.h"
#include "common/config_loader.h"
#include "common/dds/cyclone_config.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"
#include "common/nn/compute.h"
#include "common/nn/policy_net.h"
#include "common/process/malloc_tuning.h"
#include "common/weights/policy_weights.h"

namespace {

namespace actors = socnav::actors;
namespace common = socnav::common;
namespace dds = socnav::common::dds;

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int RunRobot(const socnav::config::Config& cfg, double seconds) {
  const std::unique_ptr<dds::Domain> domain = dds::OpenDomain(cfg.dds(), "robot");
  actors::RobotNodeOptions options;
  options.on_swap = [](const actors::RobotSwap& swap) {
    std::printf("swap %lu %ld %ld\n", static_cast<unsigned long>(swap.version),
                static_cast<long>(swap.received_ns), static_cast<long>(swap.swapped_ns));
    std::fflush(stdout);
  };
  actors::RobotNode node(cfg, std::make_unique<actors::SimRobotDriver>(cfg, 1), *domain, options);
  const std::atomic<bool> stop{false};
  node.Run(stop, std::chrono::duration_cast<std::chrono::nanoseconds>(
                     std::chrono::duration<double>(seconds)));
  const actors::RobotNodeCounters c = node.counters();
  std::printf("ticks %lu\nmissed_deadlines %lu\nmax_tick_ms %.3f\nswaps %lu\nrejected %lu\n",
              static_cast<unsigned long>(c.control.ticks),
              static_cast<unsigned long>(c.missed_deadlines), c.max_tick_ms,
              static_cast<unsigned long>(c.control.swaps),
              static_cast<unsigned long>(c.weights_rejected));
  const double ticks = static_cast<double>(std::max<uint64_t>(c.control.ticks, 1));
  std::printf("sense_ms %.3f\npolicy_ms %.3f\nactuate_ms %.3f\n", c.control.sense_ms_total / ticks,
              c.control.policy_ms_total / ticks, c.control.actuate_ms_total / ticks);
  std::printf("max_sense_ms %.3f\nmax_policy_ms %.3f\nmax_actuate_ms %.3f\nmax_wake_late_ms %.3f\n",
              c.control.max_sense_ms, c.control.max_policy_ms, c.control.max_actuate_ms,
              c.max_wake_late_ms);
  std::printf("realtime %d\nmemory_locked %d\n", c.realtime ? 1 : 0, c.memory_locked ? 1 : 0);
  return 0;
}

int RunPublisher(const socnav::config::Config& cfg, uint64_t count, double period_s) {
  const std::unique_ptr<dds::Domain> domain = dds::OpenDomain(cfg.dds(), "learner");
  const dds::Participant participant(*domain);
  common::weights::WeightsPublisher publisher(cfg, participant);
  torch::manual_seed(1);
  const common::nn::PolicyActor net(cfg);
  // A robot's weights reader must be there first, or the early versions go to nobody.
  if (!publisher.WaitForReaders(1, std::chrono::seconds(30))) {
    std::fprintf(stderr, "socnav_weights_perf pub: no robot appeared within 30 s\n");
    return 1;
  }
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(period_s));
  auto next = std::chrono::steady_clock::now();
  for (uint64_t version = 1; version <= count; ++version) {
    std::this_thread::sleep_until(next);
    next += period;
    const int64_t t0 = SteadyNowNs();
    const std::size_t bytes = publisher.Publish(net, version);
    std::printf("publish %lu %ld %zu\n", static_cast<unsigned long>(version), static_cast<long>(t0),
                bytes);
    std::fflush(stdout);
  }
  std::this_thread::sleep_for(period);  // the last sample's retransmits, if any
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  socnav::common::process::TuneMallocForLargeBuffers();
  CLI::App app{"socnav_weights_perf: PolicyWeights broadcast latency and robot deadlines"};
  socnav::common::AddVersionFlag(&app, argv[0]);
  app.require_subcommand(1);
  std::string config_path;
  uint32_t domain_id = 0;
  double rate_hz = 0.0;
  double seconds = 10.0;
  uint64_t count = 8;
  double period_s = 1.0;
  CLI::App* xml = app.add_subcommand("xml", "print the Cyclone XML");
  CLI::App* robot = app.add_subcommand("robot", "run a robot node");
  CLI::App* pub = app.add_subcommand("pub", "publish weights");
  for (CLI::App* sub : {xml, robot, pub}) {
    sub->add_option("--config", config_path, "config file")->required();
    sub->add_option("--domain", domain_id, "DDS domain id")->required()->check(CLI::Range(0, 232));
  }
  robot->add_option("--rate-hz", rate_hz, "control rate (default robot.rate_hz)");
  robot->add_option("-s,--seconds", seconds, "duration");
  pub->add_option("--count", count, "versions to publish");
  pub->add_option("--period-s", period_s, "seconds between versions");
  CLI11_PARSE(app, argc, argv);

  try {
    socnav::config::Config cfg = common::LoadConfig(config_path);
    common::nn::ApplyComputeConfig(cfg.compute());
    cfg.mutable_dds()->set_domain_id(domain_id);
    if (rate_hz > 0) cfg.mutable_robot()->set_rate_hz(rate_hz);
    if (xml->parsed()) {
      // For ddsperf, which has no socnav role: the transport settings without DDS Security.
      socnav::config::DdsConfig plain = cfg.dds();
      plain.clear_security();
      std::cout << dds::CycloneXml(dds::OptionsFromConfig(plain)) << "\n";
      return 0;
    }
    return robot->parsed() ? RunRobot(cfg, seconds) : RunPublisher(cfg, count, period_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav_weights_perf: %s\n", e.what());
    return 2;
  }
}
