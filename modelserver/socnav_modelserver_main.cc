// socnav-modelserver: trains the world-model ensemble on the replay's env samples every
// mbpo.model_train_every env steps and sends imagined rollouts of the newest policy to the
// replay's "model" table, until SIGINT/SIGTERM or --duration-s.
// Exit codes: 0 clean stop, 1 runtime failure (e.g. a checkpoint that does not fit), 2 bad
// config or arguments, 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "common/config_loader.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"
#include "modelserver/dds_model_server.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

}  // namespace

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace ms = socnav::modelserver;

  CLI::App app{"socnav modelserver: world-model ensemble training and imagined rollouts"};
  std::string config_path;
  std::string run_dir;
  int64_t domain = -1;
  double duration_s = 0.0;
  bool resume = false;
  app.add_option("--config", config_path, "config file (protobuf text format)")->required();
  app.add_option("--run-dir", run_dir,
                 "run directory for checkpoints and figures (default: "
                 "<run.output_dir>/<run.name>)");
  app.add_option("--domain", domain, "DDS domain id (overrides dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--duration-s", duration_s, "seconds to run; 0: until SIGINT/SIGTERM")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--resume", resume,
               "restore <run-dir>/<modelserver.checkpoint_dir>/modelserver.bundle if present");
  CLI11_PARSE(app, argc, argv);

  socnav::config::Config cfg;
  try {
    cfg = socnav::common::LoadConfig(config_path);
    if (cfg.encoder().kind() != socnav::config::OBSTACLE_MAP) {
      throw socnav::common::ConfigError(config_path +
                                        ": encoder.kind: the world model needs OBSTACLE_MAP");
    }
  } catch (const socnav::common::ConfigError& e) {
    std::fprintf(stderr, "socnav-modelserver: bad config: %s\n", e.what());
    return 2;
  }
  if (domain >= 0) cfg.mutable_dds()->set_domain_id(static_cast<uint32_t>(domain));
  if (run_dir.empty()) {
    run_dir = (std::filesystem::path(cfg.run().output_dir()) / cfg.run().name()).string();
  }

  std::unique_ptr<dds::Domain> dds_domain;
  try {
    dds_domain = dds::OpenDomain(cfg.dds());
  } catch (const dds::DomainStartupError& e) {
    std::fprintf(stderr, "socnav-modelserver: %s\n", e.what());
    return 3;
  }
  dds::Participant participant(*dds_domain);

  try {
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    ms::DdsModelServerOptions options;
    options.run_dir = run_dir;
    options.resume = resume;
    options.seed = cfg.run().seed();
    ms::DdsModelServer server(cfg, participant, options);
    spdlog::info("modelserver on DDS domain {}, run dir {}", dds_domain->id(), run_dir);
    const auto start = std::chrono::steady_clock::now();
    const auto limit = std::chrono::duration<double>(duration_s);
    server.Run([&] {
      return g_stop != 0 || (duration_s > 0.0 && std::chrono::steady_clock::now() - start >= limit);
    });
    const ms::ModelServerCounters c = server.counters();
    spdlog::info("stopped: model version {}, {} trainings, {} imagined transitions",
                 c.model_version, c.trainings, c.imagined_total);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-modelserver: %s\n", e.what());
    return 1;
  }
  return 0;
}
