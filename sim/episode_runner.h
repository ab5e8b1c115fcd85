#pragma once
// Runs scripted or random-policy episodes per scenario and writes metrics and pictures: the
// library behind `socnav-sim`, a user's first look at the world.

#include <cstdint>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "sim/metrics.h"

namespace socnav::sim {

// Who drives in socnav-sim: uniform random commands, a goal seeker, or zero commands (the
// standing-still baseline a learned policy must beat).
enum class ScriptedPolicy { kRandom, kGoalSeeking, kStandStill };

struct EpisodeRunOptions {
  config::Config cfg;
  std::vector<config::ScenarioKind> scenarios;  // each run for `episodes` rounds
  uint32_t episodes = 1;
  ScriptedPolicy policy = ScriptedPolicy::kGoalSeeking;
  uint64_t seed = 1;
  std::string out_dir;        // created if missing
  uint32_t png_episodes = 1;  // episodes per scenario that get PNGs
};

struct EpisodeRunReport {
  std::vector<EpisodeMetrics> episodes;  // one per agent per episode
  std::vector<ScenarioSummary> summary;
  std::string table;               // FormatTable of summary
  std::vector<std::string> files;  // everything written, paths under out_dir
};

// Runs the episodes and writes into out_dir: config.textproto, results.txt, results.csv,
// episodes.csv and, for the first png_episodes of each scenario, world / trajectory /
// obstacle-map PNGs. Throws std::runtime_error when out_dir cannot be written.
EpisodeRunReport RunEpisodes(const EpisodeRunOptions& options);

}  // namespace socnav::sim
