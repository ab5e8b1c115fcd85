#include "monitor/monitor_state.h"

#include <algorithm>
#include <stdexcept>

namespace socnav::monitor {

std::optional<double> ProcessStats::Value(const std::string& name) const {
  const auto it =
      std::find_if(values.begin(), values.end(), [&](const auto& v) { return v.first == name; });
  if (it == values.end()) return std::nullopt;
  return it->second;
}

MonitorState::MonitorState(std::size_t episode_window) : window_(episode_window) {
  if (window_ == 0) throw std::invalid_argument("MonitorState: the episode window must be >= 1");
}

void MonitorState::Update(ProcessStats stats) {
  const std::string name = stats.process;
  processes_[name] = std::move(stats);
}

void MonitorState::AddEpisode(EpisodeRecord episode) {
  std::deque<EpisodeRecord>& recent = episodes_[episode.scenario];
  recent.push_back(std::move(episode));
  while (recent.size() > window_) recent.pop_front();
}

std::vector<ScenarioSummary> MonitorState::Scenarios() const {
  std::vector<ScenarioSummary> out;
  for (const auto& [scenario, recent] : episodes_) {
    ScenarioSummary s;
    s.scenario = scenario;
    s.episodes = recent.size();
    std::size_t successes = 0, collisions = 0, timeouts = 0;
    double success_time = 0.0;
    for (const EpisodeRecord& e : recent) {
      successes += e.success;
      collisions += e.collision;
      timeouts += e.timeout;
      if (e.success) success_time += e.time_s;
    }
    const double n = static_cast<double>(recent.size());
    s.success_rate = successes / n;
    s.collision_rate = collisions / n;
    s.timeout_rate = timeouts / n;
    s.mean_success_time_s = successes > 0 ? success_time / successes : 0.0;
    out.push_back(s);
  }
  return out;
}

}  // namespace socnav::monitor
