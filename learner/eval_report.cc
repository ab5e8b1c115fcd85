#include "learner/eval_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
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
    "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return,env_steps";
// The layout before env_steps; its rows still read.
constexpr char kOldCurveHeader[] =
    "updates,scenario,episodes,success_rate,collision_rate,timeout_rate,mean_return";

}  // namespace

std::vector<CurvePoint> CurvePoints(const EvalResult& result) {
  std::map<std::string, std::pair<double, std::size_t>> returns;
  for (std::size_t i = 0; i < result.episodes.size() && i < result.returns.size(); ++i) {
    auto& [sum, n] = returns[result.episodes[i].scenario];
    sum += result.returns[i];
    ++n;
  }
  std::vector<CurvePoint> points;
  for (const sim::ScenarioSummary& s : sim::Summarize(result.episodes)) {
    const auto& [sum, n] = returns[s.scenario];
    points.push_back({result.updates, result.env_steps, s.scenario, s.episodes, s.success_rate,
                      s.collision_rate, s.timeout_rate, n > 0 ? sum / n : 0.0});
  }
  return points;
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
                                         const config::MetricsConfig& metrics) {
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
    rows += fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{:.6g},{}\n", p.updates, p.scenario,
                        p.episodes, p.success_rate, p.collision_rate, p.timeout_rate, p.mean_return,
                        p.env_steps.value_or(0));
  }
  common::WriteTextFile(curve.string(), rows, /*append=*/true);
  files.push_back(curve.string());

  const fs::path png = dir / "learning_curve.png";
  DrawLearningCurve(ReadCurve(curve.string()), png.string());
  files.push_back(png.string());
  return files;
}

std::vector<CurvePoint> ReadCurve(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot read", path));
  std::vector<CurvePoint> points;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || (number == 1 && (line == kCurveHeader || line == kOldCurveHeader))) {
      continue;
    }
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    CurvePoint p;
    try {
      if (fields.size() != 7 && fields.size() != 8) throw std::invalid_argument("field count");
      std::size_t used = 0;
      p.updates = std::stoull(fields[0], &used);
      p.scenario = fields[1];
      p.episodes = std::stoull(fields[2]);
      p.success_rate = std::stod(fields[3]);
      p.collision_rate = std::stod(fields[4]);
      p.timeout_rate = std::stod(fields[5]);
      p.mean_return = std::stod(fields[6]);
      if (used != fields[0].size() || p.scenario.empty()) throw std::invalid_argument("value");
      if (fields.size() == 8) {
        p.env_steps = std::stoull(fields[7], &used);
        if (used != fields[7].size()) throw std::invalid_argument("value");
      }
    } catch (const std::exception&) {
      throw std::runtime_error(
          fmt::format("{}:{}: not a curve row ({}): \"{}\"", path, number, kCurveHeader, line));
    }
    points.push_back(p);
  }
  return points;
}

void DrawLearningCurve(const std::vector<CurvePoint>& points, const std::string& path) {
  const bool by_env_steps =
      std::all_of(points.begin(), points.end(), [](const CurvePoint& p) { return p.env_steps; });
  PlotAxis x{by_env_steps ? "env steps (updates noted)" : "updates", 1.0, {}};
  std::map<std::string, PlotSeries> success, returns;  // per scenario, in name order
  double r_lo = 0.0, r_hi = 0.0;
  for (const CurvePoint& p : points) {
    const double at = static_cast<double>(by_env_steps ? *p.env_steps : p.updates);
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
  const auto lines = [](std::map<std::string, PlotSeries>& by_scenario) {
    std::vector<PlotSeries> out;
    for (auto& [scenario, series] : by_scenario) {
      series.name = scenario;
      out.push_back(std::move(series));
    }
    return out;
  };
  cv::Mat img(400, 1000, CV_8UC3, cv::Scalar(255, 255, 255));
  DrawPanel(&img, {0, 0, 500, 400}, "success rate (%)", lines(success), x, 0.0, 100.0);
  DrawPanel(&img, {500, 0, 500, 400}, "mean return", lines(returns), x, r_lo, r_hi);
  WritePng(img, path);
}

}  // namespace socnav::learner
