// socnav-replay: recovers the segment log, then serves actors' batches, imagined batches,
// watermarks, sample requests and stats over DDS until SIGINT/SIGTERM or --duration-s. Steps and
// imagined items with a policy version above the newest PolicyWeights seen are dropped. Free heap
// pages go back to the kernel once a minute.
// Exit codes: 0 clean stop, 1 unusable log or runtime failure, 2 bad config or arguments,
// 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "common/build_info.h"
#include "common/dds/participant.h"
#include "common/process/malloc_tuning.h"
#include "common/process/process_main.h"
#include "replay/dds_replay_server.h"
#include "replay/policy_version_watch.h"
#include "replay/replay_service.h"

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace process = socnav::common::process;
  namespace replay = socnav::replay;
  const std::string name = "socnav-replay";
  const std::string malloc_tuning = process::TuneMalloc();

  CLI::App app{"socnav replay: durable transition store and sampling service over DDS"};
  process::CommonOptions options;
  process::AddCommonOptions(&app, &options,
                            "run directory; the log lives in DIR/<replay.directory>");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;
  const std::optional<socnav::config::Config> cfg = process::LoadProcessConfig(name, &options);
  if (!cfg) return process::kExitBadConfig;
  const std::string log_dir =
      (std::filesystem::path(options.run_dir) / cfg->replay().directory()).string();
  const std::unique_ptr<dds::Domain> domain = process::OpenProcessDomain(name, *cfg);
  if (!domain) return process::kExitNoDomain;
  const process::StopCondition stop(options.duration_s);

  return process::RunReportingFailure(name, [&] {
    dds::Participant participant(*domain);
    spdlog::info("{}", socnav::common::BuildInfoLine(name));
    replay::ReplayService service(*cfg);
    replay::RecoveryReport report;
    try {
      report = service.Recover(log_dir);
    } catch (const replay::LogConfigMismatch& e) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
      return process::kExitBadConfig;
    }
    spdlog::info(
        "recovered {}: {} segments, {} records, {} torn tail bytes cut, {} corrupt records "
        "skipped, {} actors watermarked",
        log_dir, report.segments, report.records, report.torn_tail_bytes, report.corrupt_records,
        service.Counters().watermarks.size());
    for (const std::string& w : report.warnings) spdlog::warn("recovery: {}", w);

    replay::PolicyVersionWatch versions(participant);
    replay::DdsReplayServerOptions server_options;
    server_options.seed = cfg->run().seed();
    server_options.known_policy_version = versions.Predicate();
    replay::DdsReplayServer server(*cfg, &service, participant, server_options);
    spdlog::info("{}", malloc_tuning);
    spdlog::info("serving on DDS domain {}", domain->id());

    // Under jemalloc (the release build's malloc) a purge of its free pages; under glibc's
    // (sanitizer builds, or no libjemalloc-dev) a trim, which does not stop the heap growing.
    process::HeapTrimTimer heap_trim(std::chrono::minutes(1));
    while (!stop()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      heap_trim.Tick();
    }
    server.Stop();
    const replay::ServiceCounters c = service.Counters();
    spdlog::info("stopped: {} batches stored, {} duplicates, {} env items", c.batches,
                 c.duplicate_batches, c.env.items);
    return process::kExitOk;
  });
}
