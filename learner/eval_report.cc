#include "learner/eval_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/text_file.h"
#include "learner/plot.h"
#include "sim/render.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;

constexpr char kCurveHeader[] =
    "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return,env_steps,"
    "success_se";
// The layouts before env_steps and before success_se; their rows still read.
constexpr char kOldCurveHeader[] =
    "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return";
constexpr char kEnvStepsCurveHeader[] =
    "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return,env_steps";

// The standard error (points) of the mean of per-round success rates, or unset under 2 rounds.
std::optional<double> RoundsStandardError(
    const std::map<uint32_t, std::pair<double, double>>& by_round) {
  const std::size_t rounds = by_round.size();
  if (rounds < 2) return std::nullopt;
  std::vector<double> rates;
  for (const auto& [round, counts] : by_round)
    rates.push_back(100.0 * counts.first / counts.second);
  const double mean = std::accumulate(rates.begin(), rates.end(), 0.0) / rounds;
  double squares = 0.0;
  for (const double r : rates) squares += (r - mean) * (r - mean);
  return std::sqrt(squares / (rounds - 1) / rounds);
}

}  // namespace

std::vector<CurvePoint> CurvePoints(const EvalResult& result) {
  std::map<std::string, std::pair<double, std::size_t>> returns;
  for (std::size_t i = 0; i < result.episodes.size() && i < result.returns.size(); ++i) {
    auto& [sum, n] = returns[result.episodes[i].scenario];
    sum += result.returns[i];
    ++n;
  }
  // Per scenario, per round: (successes, agents).
  std::map<std::string, std::map<uint32_t, std::pair<double, double>>> by_round;
  if (result.rounds.size() == result.episodes.size()) {
    for (std::size_t i = 0; i < result.episodes.size(); ++i) {
      auto& [successes, agents] = by_round[result.episodes[i].scenario][result.rounds[i]];
      successes += result.episodes[i].success ? 1.0 : 0.0;
      agents += 1.0;
    }
  }
  std::vector<CurvePoint> points;
  for (const sim::ScenarioSummary& s : sim::Summarize(result.episodes)) {
    const auto& [sum, n] = returns[s.scenario];
    points.push_back({result.updates, result.env_steps, s.scenario, s.episodes, s.success_rate,
                      s.collision_rate, s.timeout_rate, n > 0 ? sum / n : 0.0,
                      RoundsStandardError(by_round[s.scenario])});
  }
  return points;
}

EvalScore ScoreOf(const std::vector<CurvePoint>& points) {
  if (points.empty()) throw std::invalid_argument("ScoreOf: no curve rows");
  EvalScore score;
  score.updates = points.front().updates;
  score.env_steps = points.front().env_steps;
  double squared_errors = 0.0;
  bool every_error = true;
  for (const CurvePoint& p : points) {
    if (p.updates != score.updates) {
      throw std::invalid_argument(
          fmt::format("ScoreOf: rows of {} and {} updates mixed", score.updates, p.updates));
    }
    score.success_rate += p.success_rate;
    score.collision_rate += p.collision_rate;
    score.timeout_rate += p.timeout_rate;
    score.mean_return += p.mean_return;
    every_error = every_error && p.success_se.has_value();
    squared_errors += p.success_se.value_or(0.0) * p.success_se.value_or(0.0);
  }
  const auto n = static_cast<double>(points.size());
  score.success_rate /= n;
  score.collision_rate /= n;
  score.timeout_rate /= n;
  score.mean_return /= n;
  if (every_error) score.success_se = std::sqrt(squared_errors) / n;
  return score;
}

std::vector<EvalScore> ScoresOf(const std::vector<CurvePoint>& curve) {
  std::map<uint64_t, std::vector<CurvePoint>> by_updates;
  for (const CurvePoint& p : curve) by_updates[p.updates].push_back(p);
  std::vector<EvalScore> scores;
  for (const auto& [updates, points] : by_updates) scores.push_back(ScoreOf(points));
  return scores;
}

bool Beats(const EvalScore& candidate, const EvalScore& incumbent) {
  constexpr double kTie = 1e-9;
  if (std::abs(candidate.success_rate - incumbent.success_rate) > kTie) {
    return candidate.success_rate > incumbent.success_rate;
  }
  if (std::abs(candidate.collision_rate - incumbent.collision_rate) > kTie) {
    return candidate.collision_rate < incumbent.collision_rate;
  }
  return candidate.mean_return > incumbent.mean_return + kTie;
}

EvalTables FormatEvalTables(const EvalResult& result) {
  EvalTables tables;
  tables.summary = sim::Summarize(result.episodes);
  tables.csv = sim::FormatCsv(tables.summary);
  tables.markdown = sim::FormatMarkdown(tables.summary);
  return tables;
}

std::vector<std::string> WriteTrajectoryPngs(const std::string& dir, const std::string& prefix,
                                             const EvalResult& result) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create: {}", dir, ec.message()));
  std::vector<std::string> files;
  for (const EvalTrajectory& t : result.trajectories) {
    const std::string path = (fs::path(dir) / (prefix + t.scenario + ".png")).string();
    sim::RenderTrajectoriesPng(path, t.layout, t.paths);
    files.push_back(path);
  }
  return files;
}

std::vector<std::string> WriteEvalReport(const std::string& eval_dir, const EvalResult& result,
                                         const config::MetricsConfig& metrics,
                                         std::optional<uint64_t> best_updates) {
  const fs::path dir(eval_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create: {}", eval_dir, ec.message()));
  const EvalTables tables = FormatEvalTables(result);
  const std::vector<CurvePoint> points = CurvePoints(result);
  const std::string stem = fmt::format("eval-{}", result.updates);
  std::vector<std::string> files;

  common::WriteTextFile((dir / (stem + ".csv")).string(), tables.csv);
  files.push_back((dir / (stem + ".csv")).string());

  std::string md = fmt::format(
      "# Evaluation after {} updates, {} env steps (policy version {})\n\nDeterministic actor "
      "(no exploration noise), {} runs per scenario.\n\n{}\n| scenario | mean return |\n"
      "|---|---|\n",
      result.updates, result.env_steps, result.policy_version,
      points.empty() ? 0 : points.front().episodes, tables.markdown);
  for (const CurvePoint& p : points)
    md += fmt::format("| {} | {:.2f} |\n", p.scenario, p.mean_return);
  md += "\n```\n" + sim::FormatTable(tables.summary, metrics) + "```\n";
  common::WriteTextFile((dir / (stem + ".md")).string(), md);
  files.push_back((dir / (stem + ".md")).string());

  const fs::path curve = dir / "curve.csv";
  std::string rows = fs::exists(curve) ? "" : std::string(kCurveHeader) + "\n";
  for (const CurvePoint& p : points) {
    rows += fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{:.6g},{},{}\n", p.updates, p.scenario,
                        p.episodes, p.success_rate, p.collision_rate, p.timeout_rate, p.mean_return,
                        p.env_steps.value_or(0),
                        p.success_se ? fmt::format("{:.4f}", *p.success_se) : "");
  }
  common::WriteTextFile(curve.string(), rows, /*append=*/true);
  files.push_back(curve.string());

  const fs::path png = dir / "learning_curve.png";
  DrawLearningCurve(ReadCurve(curve.string()), png.string(), best_updates);
  files.push_back(png.string());
  return files;
}

std::vector<CurvePoint> ReadCurve(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read", path));
  std::vector<CurvePoint> points;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || (number == 1 && (line == kCurveHeader || line == kOldCurveHeader ||
                                         line == kEnvStepsCurveHeader))) {
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    if (!line.empty() && line.back() == ',') fields.emplace_back();  // an empty last field
    CurvePoint p;
    try {
      if (fields.size() < 7 || fields.size() > 9) throw std::invalid_argument("field count");
      std::size_t used = 0;
      p.updates = std::stoull(fields[0], &used);
      p.scenario = fields[1];
      p.episodes = std::stoull(fields[2]);
      p.success_rate = std::stod(fields[3]);
      p.collision_rate = std::stod(fields[4]);
      p.timeout_rate = std::stod(fields[5]);
      p.mean_return = std::stod(fields[6]);
      if (used != fields[0].size() || p.scenario.empty()) throw std::invalid_argument("value");
      if (fields.size() >= 8) {
        p.env_steps = std::stoull(fields[7], &used);
        if (used != fields[7].size()) throw std::invalid_argument("value");
      }
      if (fields.size() == 9 && !fields[8].empty()) {
        p.success_se = std::stod(fields[8], &used);
        if (used != fields[8].size()) throw std::invalid_argument("value");
      }
    } catch (const std::exception&) {
      throw std::runtime_error(
          fmt::format("{}:{}: not a curve row ({}): \"{}\"", path, number, kCurveHeader, line));
    }
    points.push_back(p);
  }
  return points;
}

void DrawLearningCurve(const std::vector<CurvePoint>& points, const std::string& path,
                       std::optional<uint64_t> best_updates) {
  const bool by_env_steps =
      std::all_of(points.begin(), points.end(), [](const CurvePoint& p) { return p.env_steps; });
  PlotAxis x{by_env_steps ? "env steps (updates noted)" : "updates", 1.0, {}};
  const auto x_of = [by_env_steps](uint64_t updates, std::optional<uint64_t> env_steps) {
    return static_cast<double>(by_env_steps ? *env_steps : updates);
  };
  std::map<std::string, PlotSeries> success, returns;  // per scenario, in name order
  double r_lo = 0.0, r_hi = 0.0;
  for (const CurvePoint& p : points) {
    const double at = x_of(p.updates, p.env_steps);
    success[p.scenario].points.emplace_back(at, p.success_rate);
    returns[p.scenario].points.emplace_back(at, p.mean_return);
    if (by_env_steps && (x.notes.empty() || x.notes.back().first != at)) {
      x.notes.emplace_back(at, fmt::format("{}u", p.updates));
    }
    x.hi = std::max(x.hi, at);
    r_lo = std::min(r_lo, p.mean_return);
    r_hi = std::max(r_hi, p.mean_return);
  }
  if (r_hi - r_lo < 1e-9) r_hi = r_lo + 1.0;
  // The mean over scenarios first, with its standard error as the band (none where unknown);
  // update order is x order (env steps grow with updates).
  PlotSeries mean{"mean, s.e.", {}, {}};
  std::vector<PlotMarker> markers;
  for (const EvalScore& score : ScoresOf(points)) {
    const double at = x_of(score.updates, score.env_steps);
    mean.points.emplace_back(at, score.success_rate);
    mean.spread.push_back(score.success_se.value_or(0.0));
    if (best_updates == score.updates) {
      markers.push_back({{at, score.success_rate}, fmt::format("best ({}u)", score.updates)});
    }
  }
  const auto lines = [](std::map<std::string, PlotSeries>& by_scenario) {
    std::vector<PlotSeries> out;
    for (auto& [scenario, series] : by_scenario) {
      series.name = scenario;
      out.push_back(std::move(series));
    }
    return out;
  };
  std::vector<PlotSeries> success_lines{std::move(mean)};
  for (PlotSeries& s : lines(success)) success_lines.push_back(std::move(s));
  cv::Mat img(400, 1000, CV_8UC3, cv::Scalar(255, 255, 255));
  DrawPanel(&img, {0, 0, 500, 400}, "success rate (%)", success_lines, x, 0.0, 100.0, markers);
  DrawPanel(&img, {500, 0, 500, 400}, "mean return", lines(returns), x, r_lo, r_hi);
  WritePng(img, path);
}

}  // namespace socnav::learner
