#pragma once
// What socnav-monitor knows (DDS-free): the latest Stats line of every process and the most
// recent episode results, with per-scenario outcome rates over the last N episodes.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace socnav::monitor {

// One process's Stats sample.
struct ProcessStats {
  std::string process;  // unique per process, e.g. "actor-3"
  std::string role;     // "actor", "replay", "learner", ...
  int64_t timestamp_ns = 0;
  std::vector<std::pair<std::string, double>> values;  // in the sender's order

  // The value named `name`, or nullopt when the process did not report it.
  std::optional<double> Value(const std::string& name) const;
};

// One agent's finished episode (wire::EpisodeResult).
struct EpisodeRecord {
  uint32_t actor = 0;
  uint32_t world = 0;
  uint32_t agent = 0;
  uint64_t episode = 0;
  std::string scenario;
  bool success = false;
  bool collision = false;
  bool timeout = false;
  double time_s = 0.0;
  double ego_score = 0.0;     // %
  double social_score = 0.0;  // %
  double path_length_m = 0.0;
  double min_separation_m = 0.0;
  double jerk = 0.0;
  double episode_return = 0.0;
  uint64_t policy_version = 0;
};

// Outcomes of one scenario's last episodes.
struct ScenarioSummary {
  std::string scenario;
  std::size_t episodes = 0;  // in the window
  double success_rate = 0.0;
  double collision_rate = 0.0;
  double timeout_rate = 0.0;
  double mean_success_time_s = 0.0;  // arriving time over successes; 0 without any
};

class MonitorState {
 public:
  // Keeps the last `episode_window` (>= 1) episodes of each scenario.
  explicit MonitorState(std::size_t episode_window = 100);

  // Replaces the stats of stats.process with `stats`.
  void Update(ProcessStats stats);

  // Adds one episode, forgetting its scenario's oldest beyond the window.
  void AddEpisode(EpisodeRecord episode);

  // The latest stats per process name (sorted by name).
  const std::map<std::string, ProcessStats>& processes() const { return processes_; }

  // Every scenario seen, sorted by name, over its window.
  std::vector<ScenarioSummary> Scenarios() const;

  std::size_t episode_window() const { return window_; }

 private:
  std::size_t window_;
  std::map<std::string, ProcessStats> processes_;
  std::map<std::string, std::deque<EpisodeRecord>> episodes_;
};

}  // namespace socnav::monitor
