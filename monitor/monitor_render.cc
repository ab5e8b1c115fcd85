#include "monitor/monitor_render.h"

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <string>

namespace socnav::monitor {
namespace {

std::string Rate(const std::optional<double>& v) {
  if (!v) return "-";
  return std::fabs(*v) >= 1000.0 ? fmt::format("{:.0f}", *v) : fmt::format("{:.1f}", *v);
}

std::string Integer(const std::optional<double>& v) {
  return v ? fmt::format("{:.0f}", *v) : std::string("-");
}

std::string Queues(const ProcessStats& stats) {
  const std::string prefix = stat_names::kQueuePrefix;
  std::string out;
  for (const auto& [name, value] : stats.values) {
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    if (!out.empty()) out += ' ';
    out += fmt::format("{}={:.0f}", name.substr(prefix.size()), value);
  }
  return out.empty() ? "-" : out;
}

double AgeS(const ProcessStats& stats, int64_t now_ns) {
  return static_cast<double>(now_ns - stats.timestamp_ns) * 1e-9;
}

}  // namespace

std::string RenderTable(const MonitorState& state, int64_t now_ns) {
  namespace n = stat_names;
  std::string out = fmt::format(
      "{:<16} {:<12} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8} {:>6} {:>8} {:>6} {:<5}  {}\n",
      "PROCESS", "ROLE", "STEPS/S", "INSERTS/S", "SAMPLES/S", "UPDATES/S", "UPD/STEP", "POLICY",
      "LAG", "RESTARTS", "AGE_S", "STATE", "QUEUES");
  for (const auto& [name, s] : state.processes()) {
    const double age_s = AgeS(s, now_ns);
    const std::optional<double> g = s.Value(n::kUpdatesPerEnvStep);
    out += fmt::format(
        "{:<16} {:<12} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8} {:>6} {:>8} {:>6.1f} {:<5}  {}\n",
        name, s.role, Rate(s.Value(n::kStepsPerS)), Rate(s.Value(n::kInsertsPerS)),
        Rate(s.Value(n::kSamplesPerS)), Rate(s.Value(n::kUpdatesPerS)),
        g ? fmt::format("{:.2f}", *g) : std::string("-"), Integer(s.Value(n::kPolicyVersion)),
        Integer(s.Value(n::kPolicyLag)), Integer(s.Value(n::kRestarts)), age_s,
        age_s > kStaleAfterS ? "STALE" : "up", Queues(s));
  }
  out += fmt::format("\n{:<16} {:>8} {:>9} {:>10} {:>9} {:>10}   (last {} episodes)\n", "SCENARIO",
                     "EPISODES", "SUCCESS%", "COLLISION%", "TIMEOUT%", "ARRIVE_S",
                     state.episode_window());
  for (const ScenarioSummary& s : state.Scenarios()) {
    out += fmt::format(
        "{:<16} {:>8} {:>9.1f} {:>10.1f} {:>9.1f} {:>10}\n", s.scenario, s.episodes,
        100.0 * s.success_rate, 100.0 * s.collision_rate, 100.0 * s.timeout_rate,
        s.success_rate > 0.0 ? fmt::format("{:.2f}", s.mean_success_time_s) : std::string("-"));
  }
  return out;
}

std::string RenderLiveness(const MonitorState& state, int64_t now_ns) {
  std::string out = "# process age_s\n";
  for (const auto& [name, s] : state.processes()) {
    out += fmt::format("{} {:.1f}\n", name, AgeS(s, now_ns));
  }
  return out;
}

}  // namespace socnav::monitor
