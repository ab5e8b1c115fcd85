#include "learner/paper_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "common/config_loader.h"
#include "common/text_file.h"
#include "learner/plot.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;

// The methods in the paper's order, with the names its figures give them.
struct MethodName {
  const char* method;
  const char* label;
};
constexpr MethodName kMethods[] = {{"ours", "Ours"},
                                   {"ours-wo-1", "Ours w/o-1"},
                                   {"ours-wo-20", "Ours w/o-20"},
                                   {"fdmca", "FDMCA"},
                                   {"mnds", "MNDS"}};

// Position of `method` in kMethods (unknown methods after them).
std::size_t Rank(const std::string& method) {
  for (std::size_t i = 0; i < std::size(kMethods); ++i) {
    if (method == kMethods[i].method) return i;
  }
  return std::size(kMethods);
}

std::string Label(const std::string& method) {
  const std::size_t rank = Rank(method);
  return rank < std::size(kMethods) ? kMethods[rank].label : method;
}

bool PaperOrder(const std::string& a, const std::string& b) {
  return Rank(a) != Rank(b) ? Rank(a) < Rank(b) : a < b;
}

// Table II's scenarios in the paper's column order, and the paper's values for them: success %,
// arriving time (s), ego score, social score.
constexpr const char* kScenarios[] = {"passing", "towards", "crossing", "random"};
struct PaperRow {
  const char* label;
  double cells[4][4];
};
constexpr PaperRow kPaperRows[] = {
    {"FDMCA", {{100, 17.6, 97, 95}, {95, 18.0, 94, 93}, {70, 15.1, 75, 73}, {85, 21.3, 89, 86}}},
    {"MNDS", {{80, 18.6, 93, 91}, {90, 16.3, 89, 88}, {70, 13.2, 88, 86}, {80, 19.5, 90, 89}}},
    {"OURS",
     {{100, 18.1, 100, 100}, {100, 16.5, 96, 96}, {85, 15.9, 93, 93}, {100, 19.1, 99, 98}}}};

// Mean and sample standard deviation of the finite values (NaN mean when there are none).
std::pair<double, double> MeanStd(const std::vector<double>& values) {
  double sum = 0.0, squares = 0.0;
  std::size_t n = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    squares += v * v;
    ++n;
  }
  if (n == 0) return {std::nan(""), 0.0};
  const double mean = sum / static_cast<double>(n);
  if (n == 1) return {mean, 0.0};
  const double var = (squares - static_cast<double>(n) * mean * mean) / static_cast<double>(n - 1);
  return {mean, var > 0.0 ? std::sqrt(var) : 0.0};
}

// "mean ± std" with `decimals`, "mean" for one seed, "-" when nothing was measured.
std::string Cell(const std::vector<double>& values, int decimals) {
  const auto [mean, std] = MeanStd(values);
  if (std::isnan(mean)) return "-";
  std::size_t finite = 0;
  for (double v : values) finite += std::isfinite(v) ? 1 : 0;
  if (finite == 1) return fmt::format("{:.{}f}", mean, decimals);
  return fmt::format("{:.{}f} ± {:.{}f}", mean, decimals, std, decimals);
}

// The "seed-<n>" folder's seed, or nothing for another name.
std::optional<uint64_t> SeedOf(const std::string& name) {
  if (name.rfind("seed-", 0) != 0 || name.size() == 5) return std::nullopt;
  const std::string digits = name.substr(5);
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
      digits.size() > 18) {
    return std::nullopt;
  }
  return std::stoull(digits);
}

}  // namespace

PaperRuns ReadPaperRuns(const std::string& root) {
  if (!fs::is_directory(root)) {
    throw std::runtime_error(fmt::format("{}: not a folder of harness runs", root));
  }
  PaperRuns found;
  for (const fs::directory_entry& method : fs::directory_iterator(root)) {
    if (!method.is_directory()) continue;
    for (const fs::directory_entry& run : fs::directory_iterator(method.path())) {
      const std::optional<uint64_t> seed = SeedOf(run.path().filename().string());
      if (!run.is_directory() || !seed) continue;
      const fs::path table = run.path() / "final" / "table.csv";
      if (!fs::exists(table)) {
        found.unfinished.push_back(run.path().string());
        continue;
      }
      PaperRun r;
      r.method = method.path().filename().string();
      r.seed = *seed;
      r.table = sim::ParseCsv(common::ReadTextFile(table.string()), table.string());
      const fs::path config = run.path() / "config.textproto";
      if (fs::exists(config)) {
        r.eval_every_env_steps =
            common::LoadConfig(config.string()).learner().eval_every_env_steps();
      }
      const fs::path curve = run.path() / "eval" / "curve.csv";
      if (fs::exists(curve)) r.curve = ReadCurve(curve.string());
      found.runs.push_back(std::move(r));
    }
  }
  std::sort(found.runs.begin(), found.runs.end(), [](const PaperRun& a, const PaperRun& b) {
    return a.method != b.method ? PaperOrder(a.method, b.method) : a.seed < b.seed;
  });
  std::sort(found.unfinished.begin(), found.unfinished.end());
  return found;
}

std::string FormatTable2(const std::vector<PaperRun>& runs) {
  std::string header = "| method | seeds |", rule = "|---|---|";
  for (const char* scenario : kScenarios) {
    header += fmt::format(
        " {0} success % | {0} arriving time (s) | {0} ego score | {0} social "
        "score |",
        scenario);
    rule += "---|---|---|---|";
  }
  std::string md = header + "\n" + rule + "\n";
  std::vector<std::string> methods;
  for (const PaperRun& r : runs) {
    if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) {
      methods.push_back(r.method);
    }
  }
  for (const std::string& method : methods) {
    std::vector<const PaperRun*> of;
    for (const PaperRun& r : runs) {
      if (r.method == method) of.push_back(&r);
    }
    std::string line = fmt::format("| {} (this repo) | {} |", Label(method), of.size());
    for (const char* scenario : kScenarios) {
      std::vector<double> cells[4];
      for (const PaperRun* r : of) {
        for (const sim::ScenarioSummary& s : r->table) {
          if (s.scenario != scenario) continue;
          cells[0].push_back(s.success_rate);
          cells[1].push_back(s.arriving_time_s);
          cells[2].push_back(s.ego_score);
          cells[3].push_back(s.social_score);
        }
      }
      line += fmt::format(" {} | {} | {} | {} |", Cell(cells[0], 1), Cell(cells[1], 1),
                          Cell(cells[2], 1), Cell(cells[3], 1));
    }
    md += line + "\n";
  }
  for (const PaperRow& row : kPaperRows) {
    std::string line = fmt::format("| {} (paper) | - |", row.label);
    for (const auto& c : row.cells) {
      line += fmt::format(" {:g} | {:g} | {:g} | {:g} |", c[0], c[1], c[2], c[3]);
    }
    md += line + "\n";
  }
  return md;
}

std::vector<RewardPoint> AverageRewardCurves(const std::vector<PaperRun>& runs) {
  // (method, mark) -> per seed: the update count and the average reward of its evaluation there.
  struct PerSeed {
    std::vector<double> updates, rewards;
  };
  std::map<std::pair<std::string, uint64_t>, PerSeed> at;
  std::map<std::string, std::size_t> method_seeds;
  for (const PaperRun& r : runs) {
    if (r.curve.empty()) continue;
    const std::string run = fmt::format("{} seed {}", r.method, r.seed);
    if (r.eval_every_env_steps == 0) {
      throw std::runtime_error(fmt::format(
          "{}: its config.textproto sets no learner.eval_every_env_steps, so its evaluations "
          "have no env-step marks to line up with the other seeds' on Fig. 6",
          run));
    }
    // updates -> (env steps, sum of returns, scenarios): one evaluation (rows of one update
    // count, e.g. a resumed run's final evaluation repeated, are one).
    std::map<uint64_t, std::tuple<uint64_t, double, std::size_t>> evaluations;
    for (const CurvePoint& p : r.curve) {
      if (!p.env_steps) {
        throw std::runtime_error(fmt::format(
            "{}: eval/curve.csv has rows without env_steps (written before the column), which "
            "Fig. 6 cannot place",
            run));
      }
      auto& [env_steps, sum, n] = evaluations[p.updates];
      if (n == 0) env_steps = *p.env_steps;
      sum += p.mean_return;
      ++n;
    }
    ++method_seeds[r.method];
    std::set<uint64_t> marked;
    for (const auto& [updates, e] : evaluations) {
      const auto& [env_steps, sum, n] = e;
      const uint64_t mark = env_steps / r.eval_every_env_steps * r.eval_every_env_steps;
      // Before the first mark, or not the first evaluation at or past its mark.
      if (mark == 0 || !marked.insert(mark).second) continue;
      PerSeed& s = at[{r.method, mark}];
      s.updates.push_back(static_cast<double>(updates));
      s.rewards.push_back(sum / static_cast<double>(n));
    }
  }
  std::vector<RewardPoint> points;
  for (const auto& [key, s] : at) {
    RewardPoint p;
    p.method = key.first;
    p.env_steps = key.second;
    p.updates = MeanStd(s.updates).first;
    std::tie(p.mean_reward, p.std_reward) = MeanStd(s.rewards);
    p.seeds = s.rewards.size();
    p.method_seeds = method_seeds[p.method];
    points.push_back(p);
  }
  std::stable_sort(points.begin(), points.end(), [](const RewardPoint& a, const RewardPoint& b) {
    return a.method != b.method ? PaperOrder(a.method, b.method) : a.env_steps < b.env_steps;
  });
  return points;
}

std::vector<RewardPoint> FinalRewards(const std::vector<RewardPoint>& points) {
  std::vector<RewardPoint> finals;
  for (const RewardPoint& p : points) {
    if (p.seeds != p.method_seeds) continue;
    if (!finals.empty() && finals.back().method == p.method) {
      finals.back() = p;  // points are in mark order within a method
    } else {
      finals.push_back(p);
    }
  }
  return finals;
}

std::string FormatFinalRewards(const std::vector<RewardPoint>& finals) {
  std::string md = "| method | env steps | seeds | average reward |\n|---|---|---|---|\n";
  for (const RewardPoint& p : finals) {
    md += fmt::format("| {} | {} | {} | {} |\n", Label(p.method), p.env_steps, p.seeds,
                      p.seeds == 1 ? fmt::format("{:.1f}", p.mean_reward)
                                   : fmt::format("{:.1f} ± {:.1f}", p.mean_reward, p.std_reward));
  }
  return md;
}

std::string FormatRewardCsv(const std::vector<RewardPoint>& points) {
  std::string csv = "method,env_steps,seeds,method_seeds,updates,mean_reward,std_reward\n";
  for (const RewardPoint& p : points) {
    csv += fmt::format("{},{},{},{},{:.0f},{:.6g},{:.6g}\n", p.method, p.env_steps, p.seeds,
                       p.method_seeds, p.updates, p.mean_reward, p.std_reward);
  }
  return csv;
}

void DrawRewardFigure(const std::vector<RewardPoint>& points, const std::string& path) {
  // Per method in order: its series and how many of its points have fewer seeds than it has.
  std::vector<std::pair<PlotSeries, std::size_t>> lines;
  PlotAxis x{"env steps", 1.0, {}};
  double lo = 0.0, hi = 0.0;
  std::string method;
  for (const RewardPoint& p : points) {
    if (lines.empty() || p.method != method) {
      method = p.method;
      lines.push_back({{Label(p.method), {}, {}}, 0});
    }
    auto& [line, short_of_seeds] = lines.back();
    line.points.emplace_back(static_cast<double>(p.env_steps), p.mean_reward);
    line.spread.push_back(p.std_reward);
    if (p.seeds < p.method_seeds) ++short_of_seeds;
    x.hi = std::max(x.hi, static_cast<double>(p.env_steps));
    lo = std::min(lo, p.mean_reward - p.std_reward);
    hi = std::max(hi, p.mean_reward + p.std_reward);
  }
  std::vector<PlotSeries> series;
  for (auto& [line, short_of_seeds] : lines) {
    if (short_of_seeds > 0) line.name += fmt::format(" ({} points short of seeds)", short_of_seeds);
    series.push_back(std::move(line));
  }
  if (hi - lo < 1e-9) hi = lo + 1.0;
  cv::Mat img(450, 700, CV_8UC3, cv::Scalar(255, 255, 255));
  DrawPanel(&img, {0, 0, 700, 450}, "average reward (mean +- std over seeds)", series, x, lo, hi);
  WritePng(img, path);
}

std::vector<std::string> WritePaperReport(const std::string& root, const std::string& out_dir) {
  const PaperRuns found = ReadPaperRuns(root);
  if (found.runs.empty()) {
    throw std::runtime_error(
        fmt::format("{}: no finished run (<method>/seed-<n>/final/table.csv) to report", root));
  }
  const std::vector<RewardPoint> points = AverageRewardCurves(found.runs);
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw std::runtime_error(fmt::format("{}: cannot create: {}", out_dir, ec.message()));
  std::string md = "# Table II: navigation (final checkpoint of each run, socnav-eval)\n\n" +
                   FormatTable2(found.runs);
  md +=
      "\n## Fig. 6's final average reward (at the last env-step mark all of a method's seeds "
      "reached)\n\n" +
      FormatFinalRewards(FinalRewards(points));
  if (!found.unfinished.empty()) {
    md += "\nNot finished yet (left out):\n";
    for (const std::string& run : found.unfinished) md += "- " + run + "\n";
  }
  std::vector<std::string> files = {(out / "table2.md").string(), (out / "fig6.csv").string(),
                                    (out / "fig6.png").string()};
  common::WriteTextFile(files[0], md);
  common::WriteTextFile(files[1], FormatRewardCsv(points));
  DrawRewardFigure(points, files[2]);
  return files;
}

}  // namespace socnav::learner
