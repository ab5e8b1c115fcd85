#include "sim/metrics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace socnav::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The "nothing measured" value of the distance fields (see StepMetrics).
constexpr double kNone = 1e9;

// 100 · (steps satisfying `ok`) / (all steps); 100 when there are no steps.
template <typename Pred>
double Percent(const std::vector<StepMetrics>& steps, Pred ok) {
  if (steps.empty()) return 100.0;
  const auto n = std::count_if(steps.begin(), steps.end(), ok);
  return 100.0 * static_cast<double>(n) / static_cast<double>(steps.size());
}

// The mean of `values`, NaN when empty.
double Mean(const std::vector<double>& values) {
  if (values.empty()) return kNaN;
  double sum = 0.0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

// A table cell: "-" for NaN and for the no-measurement value, else fixed with `decimals`.
std::string Cell(double v, int width, int decimals) {
  if (std::isnan(v) || v >= kNone) return fmt::format("{:>{}}", "-", width);
  return fmt::format("{:>{}.{}f}", v, width, decimals);
}

// The header of the tables written before pedestrians existed, and of today's.
constexpr char kCsvHeaderBeforePedestrians[] =
    "scenario,episodes,success_rate,collision_rate,timeout_rate,arriving_time_s,ego_score,"
    "social_score,path_length_m,min_separation_m,jerk";
constexpr char kCsvHeader[] =
    "scenario,episodes,success_rate,collision_rate,timeout_rate,arriving_time_s,ego_score,"
    "social_score,path_length_m,min_separation_m,jerk,pedestrian_collision_rate";

// A CSV field: empty for NaN and for the no-measurement value, else the shortest exact form.
std::string Field(double v) {
  return std::isnan(v) || v >= kNone ? std::string() : fmt::format("{}", v);
}

}  // namespace

EpisodeRecorder::EpisodeRecorder(const config::MetricsConfig& cfg, double step_s,
                                 const Pose2& start)
    : cfg_(cfg), step_s_(step_s), last_pose_(start) {}

void EpisodeRecorder::Add(const StepMetrics& step) {
  path_length_ += std::hypot(step.pose.x - last_pose_.x, step.pose.y - last_pose_.y);
  last_pose_ = step.pose;
  steps_.push_back(step);
}

EpisodeMetrics EpisodeRecorder::Finish(const std::string& scenario, AgentStatus status,
                                       bool hit_pedestrian) const {
  EpisodeMetrics m;
  m.scenario = scenario;
  m.success = status == AgentStatus::kArrived;
  m.collision = status == AgentStatus::kCollided;
  m.pedestrian_collision = m.collision && hit_pedestrian;
  m.timeout = status == AgentStatus::kTimedOut || status == AgentStatus::kRunning;
  m.steps = steps_.size();
  m.time_s = static_cast<double>(m.steps) * step_s_;
  const double safety = cfg_.safety_distance_m();
  const double comfort = cfg_.comfort_distance_m();
  m.ego_score = Percent(steps_, [&](const StepMetrics& s) { return s.min_laser_m >= safety; });
  m.social_score =
      Percent(steps_, [&](const StepMetrics& s) { return s.nearest_dynamic_m >= comfort; });
  m.path_length_m = path_length_;
  for (const StepMetrics& s : steps_)
    m.min_separation_m = std::min(m.min_separation_m, s.min_separation_m);
  if (steps_.size() >= 3) {
    double sum = 0.0;
    for (std::size_t t = 2; t < steps_.size(); ++t) {
      sum += std::abs(steps_[t].velocity.v - 2.0 * steps_[t - 1].velocity.v +
                      steps_[t - 2].velocity.v);
    }
    m.jerk = sum / (step_s_ * step_s_) / static_cast<double>(steps_.size() - 2);
  }
  return m;
}

std::vector<ScenarioSummary> Summarize(const std::vector<EpisodeMetrics>& episodes) {
  std::map<std::string, std::vector<const EpisodeMetrics*>> by_scenario;
  for (const EpisodeMetrics& e : episodes) by_scenario[e.scenario].push_back(&e);
  std::vector<ScenarioSummary> rows;
  for (const auto& [scenario, list] : by_scenario) {
    ScenarioSummary s;
    s.scenario = scenario;
    s.episodes = list.size();
    const double n = static_cast<double>(list.size());
    std::vector<double> times, paths, ego, social, jerk;
    double successes = 0.0, collisions = 0.0, timeouts = 0.0, pedestrian_collisions = 0.0;
    s.min_separation_m = kNone;
    for (const EpisodeMetrics* e : list) {
      successes += e->success ? 1.0 : 0.0;
      collisions += e->collision ? 1.0 : 0.0;
      pedestrian_collisions += e->pedestrian_collision ? 1.0 : 0.0;
      timeouts += e->timeout ? 1.0 : 0.0;
      if (e->success) {
        times.push_back(e->time_s);
        paths.push_back(e->path_length_m);
      }
      ego.push_back(e->ego_score);
      social.push_back(e->social_score);
      jerk.push_back(e->jerk);
      s.min_separation_m = std::min(s.min_separation_m, e->min_separation_m);
    }
    s.success_rate = 100.0 * successes / n;
    s.collision_rate = 100.0 * collisions / n;
    s.pedestrian_collision_rate = 100.0 * pedestrian_collisions / n;
    s.timeout_rate = 100.0 * timeouts / n;
    s.arriving_time_s = Mean(times);
    s.path_length_m = Mean(paths);
    s.ego_score = Mean(ego);
    s.social_score = Mean(social);
    s.jerk = Mean(jerk);
    rows.push_back(s);
  }
  return rows;
}

std::string FormatTable(const std::vector<ScenarioSummary>& rows,
                        const config::MetricsConfig& cfg) {
  std::string out = fmt::format(
      "Thresholds: safety distance {:.2f} m (ego score: % of steps with min laser range >= it), "
      "comfort distance {:.2f} m (social score: % of steps with no dynamic obstacle closer)\n",
      cfg.safety_distance_m(), cfg.comfort_distance_m());
  out += "Jerk: mean |v_t - 2 v_(t-1) + v_(t-2)| / dt^2 of the linear velocity, m/s^3\n";
  out +=
      "Arriving time and path length: mean over successful episodes (\"-\" when none); "
      "min separation: smallest surface-to-surface distance to other agents and pedestrians; "
      "ped_coll%: collisions with a pedestrian (part of collision%); "
      "runs: one per agent per episode (every policy-sharing agent is evaluated)\n";
  out += fmt::format("{:<10}{:>9}{:>10}{:>11}{:>10}{:>10}{:>9}{:>8}{:>8}{:>11}{:>9}{:>10}\n",
                     "scenario", "runs", "success%", "collision%", "timeout%", "arrive_s", "path_m",
                     "ego", "social", "min_sep_m", "jerk", "ped_coll%");
  for (const ScenarioSummary& r : rows) {
    out += fmt::format("{:<10}{:>9}", r.scenario, r.episodes);
    out += Cell(r.success_rate, 10, 1) + Cell(r.collision_rate, 11, 1) +
           Cell(r.timeout_rate, 10, 1) + Cell(r.arriving_time_s, 10, 2) +
           Cell(r.path_length_m, 9, 2) + Cell(r.ego_score, 8, 1) + Cell(r.social_score, 8, 1) +
           Cell(r.min_separation_m, 11, 2) + Cell(r.jerk, 9, 2) +
           Cell(r.pedestrian_collision_rate, 10, 1) + "\n";
  }
  return out;
}

std::string FormatMarkdown(const std::vector<ScenarioSummary>& rows) {
  const auto cell = [](double v, int decimals) {
    return std::isnan(v) || v >= kNone ? std::string("-") : fmt::format("{:.{}f}", v, decimals);
  };
  std::string out =
      "| scenario | runs | success % | arriving time (s) | ego score | social score | "
      "collision % | timeout % | path length (m) | min separation (m) | jerk (m/s³) | "
      "pedestrian collision % |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ScenarioSummary& r : rows) {
    out +=
        fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", r.scenario,
                    r.episodes, cell(r.success_rate, 1), cell(r.arriving_time_s, 2),
                    cell(r.ego_score, 1), cell(r.social_score, 1), cell(r.collision_rate, 1),
                    cell(r.timeout_rate, 1), cell(r.path_length_m, 2), cell(r.min_separation_m, 2),
                    cell(r.jerk, 2), cell(r.pedestrian_collision_rate, 1));
  }
  return out;
}

std::string FormatCsv(const std::vector<ScenarioSummary>& rows) {
  std::string out = std::string(kCsvHeader) + "\n";
  for (const ScenarioSummary& r : rows) {
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", r.scenario, r.episodes,
                       Field(r.success_rate), Field(r.collision_rate), Field(r.timeout_rate),
                       Field(r.arriving_time_s), Field(r.ego_score), Field(r.social_score),
                       Field(r.path_length_m), Field(r.min_separation_m), Field(r.jerk),
                       Field(r.pedestrian_collision_rate));
  }
  return out;
}

std::vector<ScenarioSummary> ParseCsv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || (line != kCsvHeader && line != kCsvHeaderBeforePedestrians)) {
    throw std::runtime_error(
        fmt::format("{}:1: not a results table: the header is not \"{}\"", source, kCsvHeader));
  }
  const std::string header = line;
  const std::size_t columns = line == kCsvHeader ? 12 : 11;
  std::vector<ScenarioSummary> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    std::vector<std::string> fields;
    std::stringstream ss(line + ",");
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    const auto number_at = [&](std::size_t i) {
      if (fields[i].empty()) return kNaN;
      std::size_t used = 0;
      const double v = std::stod(fields[i], &used);
      if (used != fields[i].size()) throw std::invalid_argument("trailing text");
      return v;
    };
    ScenarioSummary r;
    r.pedestrian_collision_rate = kNaN;
    try {
      if (fields.size() != columns || fields[0].empty()) throw std::invalid_argument("fields");
      r.scenario = fields[0];
      const double episodes = number_at(1);
      if (!(episodes >= 0) || episodes != std::floor(episodes)) {
        throw std::invalid_argument("episodes");
      }
      r.episodes = static_cast<std::size_t>(episodes);
      double* const values[] = {&r.success_rate,  &r.collision_rate,
                                &r.timeout_rate,  &r.arriving_time_s,
                                &r.ego_score,     &r.social_score,
                                &r.path_length_m, &r.min_separation_m,
                                &r.jerk,          &r.pedestrian_collision_rate};
      for (std::size_t i = 0; i + 2 < columns; ++i) *values[i] = number_at(i + 2);
    } catch (const std::exception&) {
      throw std::runtime_error(fmt::format("{}:{}: not a results row ({} fields: {}): \"{}\"",
                                           source, number, columns, header, line));
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace socnav::sim
