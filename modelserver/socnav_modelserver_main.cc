// socnav-modelserver: trains the world-model ensemble on the replay's env samples every
// mbpo.model_train_every env steps and sends imagined rollouts of the newest policy to the
// replay's "model" table, until SIGINT/SIGTERM or --duration-s.
// Exit codes (common/process/process_main.h): 0 clean stop, 1 runtime failure (e.g. a checkpoint
// that does not fit), 2 bad config or arguments, 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>

#include "common/build_info.h"
#include "common/config_loader.h"
#include "common/dds/participant.h"
#include "common/process/process_main.h"
#include "common/weights/weights_signature.h"
#include "modelserver/dds_model_server.h"

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace ms = socnav::modelserver;
  namespace process = socnav::common::process;
  const std::string name = "socnav-modelserver";
  const std::string malloc_tuning = process::TuneMalloc();

  CLI::App app{"socnav modelserver: world-model ensemble training and imagined rollouts"};
  process::CommonOptions common;
  bool resume = false;
  process::AddCommonOptions(&app, &common,
                            "run directory for checkpoints and figures (default: "
                            "<run.output_dir>/<run.name>)");
  app.add_flag("--resume", resume,
               "restore <run-dir>/<modelserver.checkpoint_dir>/modelserver.bundle if present");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;

  const std::optional<socnav::config::Config> cfg =
      process::LoadProcessConfig(name, &common, [&](const socnav::config::Config& c) {
        if (c.encoder().kind() != socnav::config::OBSTACLE_MAP) {
          throw socnav::common::ConfigError(common.config_path +
                                            ": encoder.kind: the world model needs OBSTACLE_MAP");
        }
        socnav::common::weights::RequireWeightsKeys(c);
      });
  if (!cfg) return process::kExitBadConfig;
  const std::unique_ptr<dds::Domain> domain = process::OpenProcessDomain(name, *cfg);
  if (!domain) return process::kExitNoDomain;
  const process::StopCondition stop(common.duration_s);

  return process::RunReportingFailure(name, [&] {
    dds::Participant participant(*domain);
    ms::DdsModelServerOptions options;
    options.run_dir = common.run_dir;
    options.resume = resume;
    options.seed = cfg->run().seed();
    ms::DdsModelServer server(*cfg, participant, options);
    spdlog::info("{}", socnav::common::BuildInfoLine(name));
    spdlog::info("{}", malloc_tuning);
    spdlog::info("modelserver on DDS domain {}, run dir {}", domain->id(), common.run_dir);
    server.Run([&] { return stop(); });
    const ms::ModelServerCounters c = server.counters();
    spdlog::info("stopped: model version {}, {} trainings, {} imagined transitions",
                 c.model_version, c.trainings, c.imagined_total);
    return process::kExitOk;
  });
}
