// socnav-td3-profile: where one TD3 update's time goes at a config's networks and batch size.
// Times --updates updates on random batches (after --warmup), then profiles as many again and
// prints, as Markdown, updates/s, operator calls per update and the costliest operators by self
// time, with the time spent outside LibTorch's operators. Run with OPENBLAS_NUM_THREADS=1.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <exception>
#include <iostream>

#include "bench/op_profile.h"
#include "bench/td3_batch.h"
#include "common/build_info.h"
#include "common/config_loader.h"
#include "common/nn/compute.h"
#include "common/process/malloc_tuning.h"
#include "learner/td3.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Seconds {
  double wall = 0.0;
  double cpu = 0.0;  // of the whole process, every thread
};

// Wall and CPU time of `updates` updates.
Seconds SecondsOf(socnav::learner::Td3& td3, const socnav::learner::Td3Batch& batch, int updates) {
  const auto start = Clock::now();
  const std::clock_t cpu_start = std::clock();
  for (int i = 0; i < updates; ++i) td3.Update(batch);
  return {std::chrono::duration<double>(Clock::now() - start).count(),
          static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"socnav-td3-profile: operator profile of TD3 updates"};
  socnav::common::AddVersionFlag(&app, argv[0]);
  std::string config_path;
  int updates = 200, warmup = 50, threads = 1, rows = 25;
  int64_t batch_size = 0;
  app.add_option("--config", config_path, "config file (its policy, map and td3 sections)")
      ->required();
  app.add_option("--batch", batch_size, "batch size (default td3.batch_size)");
  app.add_option("--updates", updates, "updates timed, then as many profiled")
      ->check(CLI::PositiveNumber);
  app.add_option("--warmup", warmup, "updates before timing")->check(CLI::NonNegativeNumber);
  app.add_option("--threads", threads, "intra-op threads")->check(CLI::PositiveNumber);
  app.add_option("--rows", rows, "operators listed")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  // As the learner process and the benchmarks run (no page faults from freed large buffers).
  socnav::common::process::TuneMallocForLargeBuffers();
  try {
    socnav::config::Config cfg = socnav::common::LoadConfig(config_path);
    cfg.mutable_compute()->set_intra_op_threads(threads);
    const torch::Device device = socnav::common::nn::ApplyComputeConfig(cfg.compute());
    const int64_t b = batch_size > 0 ? batch_size : cfg.td3().batch_size();
    torch::manual_seed(2);
    socnav::learner::Td3 td3(
        cfg.td3(), [&] { return std::make_shared<socnav::common::nn::PolicyActor>(cfg); },
        [&] { return std::make_shared<socnav::common::nn::PolicyCritic>(cfg); }, device);
    const socnav::learner::Td3Batch batch = socnav::bench::RandomTd3Batch(cfg, b, device);
    SecondsOf(td3, batch, warmup);
    const Seconds timed = SecondsOf(td3, batch, updates);
    socnav::bench::OpProfile profile;
    profile.Start();
    const double profiled_s = SecondsOf(td3, batch, updates).wall;
    const socnav::bench::OpProfileReport report = profile.Stop();
    std::cout << fmt::format(
        "# TD3 update profile\n\n{}\n\nconfig `{}`, batch {}, {} intra-op thread(s), {} updates "
        "timed after {} of warm-up, then {} profiled.\n\n"
        "- updates per CPU second: **{:.1f}** ({:.2f} CPU ms per update; the figure that other "
        "load on the machine disturbs least)\n"
        "- updates per wall second: {:.1f} ({:.2f} ms per update; {:.2f} ms while profiled)\n"
        "- operator calls per update: {:.0f} ({:.0f} called from outside any operator)\n"
        "- time inside top-level operators: {:.1f} % of the profiled wall time\n\n",
        socnav::common::BuildInfoLine("socnav-td3-profile"), config_path, b, threads, updates,
        warmup, updates, updates / timed.cpu, 1e3 * timed.cpu / updates, updates / timed.wall,
        1e3 * timed.wall / updates, 1e3 * profiled_s / updates,
        static_cast<double>(report.calls) / updates,
        static_cast<double>(report.top_level_calls) / updates,
        100.0 * report.in_operators_s / profiled_s);
    std::cout << socnav::bench::OpProfileTable(report, updates, profiled_s, rows);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-td3-profile: %s\n", e.what());
    return 2;
  }
}
