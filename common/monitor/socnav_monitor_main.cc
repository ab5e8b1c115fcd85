// socnav-monitor: subscribes to every process's Stats and the actors' EpisodeResults, prints a
// live table every --interval-s and appends monitor.csv / episodes.csv under --run-dir.
// Exit codes: 0 clean stop, 1 runtime failure, 2 bad config or arguments, 3 no DDS domain.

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
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/monitor/csv_sink.h"
#include "common/monitor/from_wire.h"
#include "common/monitor/monitor_render.h"
#include "common/monitor/monitor_state.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

int64_t WallClockNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace monitor = socnav::common::monitor;

  CLI::App app{"socnav monitor: live table of every process's stats, CSV logs"};
  std::string config_path;
  std::string run_dir;
  int64_t domain = -1;
  double duration_s = 0.0;
  double interval_s = 1.0;
  std::size_t window = 100;
  bool plain = false;
  app.add_option("--config", config_path, "config file (protobuf text format)")->required();
  app.add_option("--run-dir", run_dir,
                 "folder for monitor.csv and episodes.csv (default: <run.output_dir>/<run.name>)");
  app.add_option("--domain", domain, "DDS domain id (overrides dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--duration-s", duration_s, "seconds to run; 0: until SIGINT/SIGTERM")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--interval-s", interval_s, "seconds between table refreshes")
      ->check(CLI::PositiveNumber);
  app.add_option("--episodes", window, "episodes per scenario in the success rates")
      ->check(CLI::PositiveNumber);
  app.add_flag("--plain", plain, "print each table after the last, no screen clearing (logs)");
  CLI11_PARSE(app, argc, argv);

  socnav::config::Config cfg;
  try {
    cfg = socnav::common::LoadConfig(config_path);
  } catch (const socnav::common::ConfigError& e) {
    std::fprintf(stderr, "socnav-monitor: bad config: %s\n", e.what());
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
    std::fprintf(stderr, "%s: %s\n", "socnav-monitor", e.what());
    return 3;
  }
  dds::Participant participant(*dds_domain);

  try {
    dds::Topic<socnav::wire::Stats> stats_topic(participant);
    dds::Topic<socnav::wire::EpisodeResult> episodes_topic(participant);
    dds::Reader<socnav::wire::Stats> stats(participant, stats_topic, dds::qos::Stats());
    dds::Reader<socnav::wire::EpisodeResult> episodes(participant, episodes_topic,
                                                      dds::qos::EpisodeResults());
    monitor::MonitorState state(window);
    monitor::CsvSink csv(run_dir);
    spdlog::info("monitoring DDS domain {}; CSV in {}", dds_domain->id(), run_dir);

    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    const auto start = std::chrono::steady_clock::now();
    const auto interval = std::chrono::duration<double>(interval_s);
    auto next_render = start + interval;
    while (!g_stop && (duration_s == 0.0 || std::chrono::steady_clock::now() - start <
                                                std::chrono::duration<double>(duration_s))) {
      stats.WaitForData(std::chrono::milliseconds(50));
      {
        const auto loan = stats.TakeLoan();
        for (std::size_t i = 0; i < loan.size(); ++i) {
          if (!loan.valid(i)) continue;
          monitor::ProcessStats s = monitor::FromWire(loan[i]);
          csv.Write(s);
          state.Update(std::move(s));
        }
      }
      {
        const auto loan = episodes.TakeLoan();
        for (std::size_t i = 0; i < loan.size(); ++i) {
          if (!loan.valid(i)) continue;
          monitor::EpisodeRecord e = monitor::FromWire(loan[i]);
          csv.Write(e, WallClockNs());
          state.AddEpisode(std::move(e));
        }
      }
      if (std::chrono::steady_clock::now() >= next_render) {
        next_render += interval;
        csv.Flush();
        const std::string table = monitor::RenderTable(state, WallClockNs());
        std::fputs(plain ? "\n" : monitor::kClearScreen, stdout);
        std::fputs(table.c_str(), stdout);
        std::fflush(stdout);
      }
    }
    csv.Flush();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-monitor: %s\n", e.what());
    return 1;
  }
  return 0;
}
