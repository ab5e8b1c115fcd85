// socnav-sim: runs scripted or random-policy episodes and writes the metrics table and PNGs.
// Exit codes: 0 done, 2 bad command line or config, 1 any other failure.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "common/build_info.h"
#include "common/config_loader.h"
#include "sim/episode_runner.h"
#include "sim/scenario.h"

namespace {

constexpr int kUsageError = 2;

}  // namespace

int main(int argc, char** argv) {
  using socnav::config::ScenarioKind;
  CLI::App app{"socnav-sim: run crowd-navigation episodes with a scripted or random policy"};
  socnav::common::AddVersionFlag(&app, argv[0]);
  std::string config_path;
  std::string scenario = "config";
  std::string policy = "scripted";
  std::string out_dir;
  uint32_t episodes = 0;
  uint64_t seed = 0;
  uint32_t png_episodes = 1;
  app.add_option("-c,--config", config_path, "config file (text-format protobuf)")->required();
  app.add_option("-s,--scenario", scenario,
                 "config (the config's mix, each in turn), all, random, passing, towards, crossing")
      ->check(CLI::IsMember({"config", "all", "random", "passing", "towards", "crossing"}));
  app.add_option("-p,--policy", policy, "scripted (goal seeking), random or still (zero commands)")
      ->check(CLI::IsMember({"scripted", "random", "still"}));
  app.add_option("-n,--episodes", episodes, "rounds per scenario (default: run.episodes)");
  app.add_option("--seed", seed, "seed (default: run.seed)");
  app.add_option("-o,--out", out_dir, "output folder (default: <run.output_dir>/<run.name>-sim)");
  app.add_option("--png-episodes", png_episodes, "episodes per scenario that get PNGs");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kUsageError;
  }

  socnav::sim::EpisodeRunOptions options;
  try {
    options.cfg = socnav::common::LoadConfig(config_path);
  } catch (const socnav::common::ConfigError& e) {
    std::cerr << "socnav-sim: bad config: " << e.what() << "\n";
    return kUsageError;
  }
  const auto& run = options.cfg.run();
  if (scenario == "config") {
    for (int kind : options.cfg.scenario().kinds()) {
      options.scenarios.push_back(static_cast<ScenarioKind>(kind));
    }
    if (options.scenarios.empty()) options.scenarios.push_back(socnav::config::RANDOM);
  } else {
    for (ScenarioKind kind : {socnav::config::PASSING, socnav::config::TOWARDS,
                              socnav::config::CROSSING, socnav::config::RANDOM}) {
      if (scenario == "all" || scenario == socnav::sim::ScenarioName(kind)) {
        options.scenarios.push_back(kind);
      }
    }
  }
  options.episodes = episodes > 0 ? episodes : run.episodes();
  options.seed = seed > 0 ? seed : run.seed();
  options.policy = policy == "random"  ? socnav::sim::ScriptedPolicy::kRandom
                   : policy == "still" ? socnav::sim::ScriptedPolicy::kStandStill
                                       : socnav::sim::ScriptedPolicy::kGoalSeeking;
  options.out_dir = !out_dir.empty() ? out_dir : run.output_dir() + "/" + run.name() + "-sim";
  options.png_episodes = png_episodes;
  try {
    const socnav::sim::EpisodeRunReport report = socnav::sim::RunEpisodes(options);
    std::cout << report.table << "\nwrote " << report.files.size() << " files under "
              << options.out_dir << "\n";
  } catch (const std::exception& e) {
    std::cerr << "socnav-sim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
