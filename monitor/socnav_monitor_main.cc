// socnav-monitor: subscribes to every process's Stats and the actors' EpisodeResults, prints a
// live table every --interval-s, appends monitor.csv / episodes.csv under --run-dir and replaces
// its `liveness` file (each process's stats age, read by deploy/launch.sh) at every refresh.
// Exit codes: 0 clean stop, 1 runtime failure, 2 bad config or arguments, 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "common/build_info.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/stats_publisher.h"
#include "common/dds/topic.h"
#include "common/process/process_main.h"
#include "monitor/csv_sink.h"
#include "monitor/from_wire.h"
#include "monitor/monitor_render.h"
#include "monitor/monitor_state.h"

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace monitor = socnav::monitor;
  namespace process = socnav::common::process;
  using dds::WallClockNs;
  const std::string name = "socnav-monitor";
  // DDS's 1 MiB receive buffers fill slowly at a monitor's few samples per second; mmapped, each
  // one's pages go when it is freed instead of staying in the heap while the next one fills.
  const std::string malloc_tuning = process::TuneMalloc(std::size_t{256} << 10);

  CLI::App app{"socnav monitor: live table of every process's stats, CSV logs"};
  process::CommonOptions options;
  double interval_s = 1.0;
  std::size_t window = 100;
  bool plain = false;
  process::AddCommonOptions(&app, &options, "folder for monitor.csv and episodes.csv");
  app.add_option("--interval-s", interval_s, "seconds between table refreshes")
      ->check(CLI::PositiveNumber);
  app.add_option("--episodes", window, "episodes per scenario in the success rates")
      ->check(CLI::PositiveNumber);
  app.add_flag("--plain", plain, "print each table after the last, no screen clearing (logs)");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;
  const std::optional<socnav::config::Config> cfg = process::LoadProcessConfig(name, &options);
  if (!cfg) return process::kExitBadConfig;
  const std::unique_ptr<dds::Domain> domain = process::OpenProcessDomain(name, *cfg);
  if (!domain) return process::kExitNoDomain;
  const process::StopCondition stop(options.duration_s);

  return process::RunReportingFailure(name, [&] {
    dds::Participant participant(*domain);
    dds::Topic<socnav::wire::Stats> stats_topic(participant);
    dds::Topic<socnav::wire::EpisodeResult> episodes_topic(participant);
    dds::Reader<socnav::wire::Stats> stats(participant, stats_topic, dds::qos::Stats());
    dds::Reader<socnav::wire::EpisodeResult> episodes(participant, episodes_topic,
                                                      dds::qos::EpisodeResults());
    monitor::MonitorState state(window);
    monitor::CsvSink csv(options.run_dir);
    spdlog::info("{}", socnav::common::BuildInfoLine(name));
    spdlog::info("{}", malloc_tuning);
    spdlog::info("monitoring DDS domain {}; CSV in {}", domain->id(), options.run_dir);

    const auto interval = std::chrono::duration<double>(interval_s);
    auto next_render = std::chrono::steady_clock::now() + interval;
    bool liveness_warned = false;
    while (!stop()) {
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
        const int64_t now = WallClockNs();
        if (!csv.ReplaceLiveness(monitor::RenderLiveness(state, now)) && !liveness_warned) {
          spdlog::warn("cannot write {}/liveness: launch.sh cannot see hung processes",
                       options.run_dir);
          liveness_warned = true;
        }
        const std::string table = monitor::RenderTable(state, now);
        std::fputs(plain ? "\n" : monitor::kClearScreen, stdout);
        std::fputs(table.c_str(), stdout);
        std::fflush(stdout);
      }
    }
    csv.Flush();
    return process::kExitOk;
  });
}
