// socnav-replay: recovers the segment log, then serves actors' batches, imagined batches,
// watermarks, sample requests and stats over DDS until SIGINT/SIGTERM or --duration-s. Steps and
// imagined items with a policy version above the newest PolicyWeights seen are dropped.
// Exit codes: 0 clean stop, 1 unusable log or runtime failure, 2 bad config or arguments,
// 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "common/config_loader.h"
#include "common/dds/dds_error.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"
#include "replay/dds_replay_server.h"
#include "replay/policy_version_watch.h"
#include "replay/replay_service.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

}  // namespace

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace replay = socnav::replay;

  CLI::App app{"socnav replay: durable transition store and sampling service over DDS"};
  std::string config_path;
  std::string run_dir;
  int64_t domain = -1;
  double duration_s = 0.0;
  app.add_option("--config", config_path, "config file (protobuf text format)")->required();
  app.add_option("--run-dir", run_dir,
                 "run directory; the log lives in DIR/<replay.directory> (default: "
                 "<run.output_dir>/<run.name>)");
  app.add_option("--domain", domain, "DDS domain id (overrides dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--duration-s", duration_s, "seconds to serve; 0: until SIGINT/SIGTERM")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);

  socnav::config::Config cfg;
  try {
    cfg = socnav::common::LoadConfig(config_path);
  } catch (const socnav::common::ConfigError& e) {
    std::fprintf(stderr, "socnav-replay: bad config: %s\n", e.what());
    return 2;
  }
  if (domain >= 0) cfg.mutable_dds()->set_domain_id(static_cast<uint32_t>(domain));
  if (run_dir.empty()) {
    run_dir = (std::filesystem::path(cfg.run().output_dir()) / cfg.run().name()).string();
  }
  const std::string log_dir = (std::filesystem::path(run_dir) / cfg.replay().directory()).string();

  std::unique_ptr<dds::Domain> dds_domain;
  try {
    dds_domain = dds::OpenDomain(cfg.dds());
  } catch (const dds::DomainStartupError& e) {
    std::fprintf(stderr, "%s: %s\n", "socnav-replay", e.what());
    return 3;
  }
  dds::Participant participant(*dds_domain);

  try {
    replay::ReplayService service(cfg);
    const socnav::replay::RecoveryReport report = service.Recover(log_dir);
    spdlog::info(
        "recovered {}: {} segments, {} records, {} torn tail bytes cut, {} corrupt records "
        "skipped, {} actors watermarked",
        log_dir, report.segments, report.records, report.torn_tail_bytes, report.corrupt_records,
        service.Counters().watermarks.size());
    for (const std::string& w : report.warnings) spdlog::warn("recovery: {}", w);

    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    replay::PolicyVersionWatch versions(participant);
    replay::DdsReplayServerOptions server_options;
    server_options.seed = cfg.run().seed();
    server_options.known_policy_version = versions.Predicate();
    replay::DdsReplayServer server(cfg, &service, participant, server_options);
    spdlog::info("serving on DDS domain {}", dds_domain->id());

    const auto start = std::chrono::steady_clock::now();
    const auto limit = std::chrono::duration<double>(duration_s);
    while (!g_stop && (duration_s == 0.0 || std::chrono::steady_clock::now() - start < limit)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    server.Stop();
    const replay::ServiceCounters c = service.Counters();
    spdlog::info("stopped: {} batches stored, {} duplicates, {} env items", c.batches,
                 c.duplicate_batches, c.env.items);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-replay: %s\n", e.what());
    return 1;
  }
  return 0;
}
