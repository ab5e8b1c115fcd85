// socnav-soak-plot: bench/soak.sh's figure from its soak.csv (t_s,process,rss_mb,throughput_name,
// throughput; one row per sample per process, throughput empty when the interval had none):
// a PNG with two panels against time, each process's resident memory in MB and its throughput as
// a percentage of its own mean after the warm-up (the processes count different things: env
// steps, inserts, updates, imagined transitions, ticks; without samples after the warm-up, of the
// mean of all its samples), its top fitted to the values after the warm-up, at most 300 %.
//   socnav-soak-plot --csv soak.csv --out soak.png [--warmup-s 300]
// Exit codes: 0 written, 1 unreadable or malformed CSV (the message names the file and line) or
// an unwritable PNG, 2 bad arguments.

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "common/build_info.h"
#include "learner/plot.h"

namespace {

namespace learner = socnav::learner;

constexpr char kHeader[] = "t_s,process,rss_mb,throughput_name,throughput";
// The throughput panel's top at most, in % of the mean: a burst or the start-up above it is drawn
// at the top edge, so that it does not flatten the lines around 100 %.
constexpr double kThroughputTopPct = 300.0;

// One sample of one process.
struct Sample {
  double t_s = 0.0;
  double rss_mb = 0.0;
  std::optional<double> throughput;
};

// The comma-separated fields of `line`, empty ones included.
std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields(1);
  for (const char c : line) {
    if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

// `text` as a finite number; throws std::runtime_error "<where>: <column> '<text>' is not a
// number" otherwise.
double ParseNumber(const std::string& text, const std::string& column, const std::string& where) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value)) {
    throw std::runtime_error(fmt::format("{}: {} '{}' is not a number", where, column, text));
  }
  return value;
}

// The samples of soak.csv at `path` per process, in file order; throws std::runtime_error naming
// the file (and the line) when it cannot be read, its header is not kHeader or a row is malformed.
std::map<std::string, std::vector<Sample>> ReadSoakCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open", path));
  std::string line;
  if (!std::getline(in, line) || line != kHeader) {
    throw std::runtime_error(
        fmt::format("{}:1: header is '{}', expected '{}'", path, line, kHeader));
  }
  std::map<std::string, std::vector<Sample>> out;
  for (int number = 2; std::getline(in, line); ++number) {
    const std::string where = fmt::format("{}:{}", path, number);
    const std::vector<std::string> f = SplitFields(line);
    if (f.size() != 5) {
      throw std::runtime_error(
          fmt::format("{}: {} fields, expected 5 ({})", where, f.size(), kHeader));
    }
    if (f[1].empty()) throw std::runtime_error(fmt::format("{}: empty process name", where));
    Sample s;
    s.t_s = ParseNumber(f[0], "t_s", where);
    s.rss_mb = ParseNumber(f[2], "rss_mb", where);
    if (!f[4].empty()) {
      if (f[3].empty()) {
        throw std::runtime_error(fmt::format("{}: a throughput without a throughput_name", where));
      }
      s.throughput = ParseNumber(f[4], "throughput", where);
    }
    out[f[1]].push_back(s);
  }
  if (out.empty()) throw std::runtime_error(fmt::format("{}: no samples", path));
  return out;
}

// The legend order of process `name`: learner, model server, replay, actors, robot, monitor, then
// the rest (so that the palette's repeat pairs the largest resident set with the smallest).
std::tuple<int, std::string> LegendRank(const std::string& name) {
  static const char* const kOrder[] = {"learner", "modelserver", "replay",
                                       "actor",   "robot",       "monitor"};
  const std::string kind = name.substr(0, name.find('-'));
  const auto* it = std::find(std::begin(kOrder), std::end(kOrder), kind);
  return {static_cast<int>(it - std::begin(kOrder)), name};
}

// The mean throughput of `samples` at or after `warmup_s` (of all of them when none is); nullopt
// without any throughput or with a mean of 0.
std::optional<double> ReferenceThroughput(const std::vector<Sample>& samples, double warmup_s) {
  for (const bool after_warmup : {true, false}) {
    double sum = 0.0;
    int n = 0;
    for (const Sample& s : samples) {
      if (s.throughput && (!after_warmup || s.t_s >= warmup_s)) {
        sum += *s.throughput;
        ++n;
      }
    }
    if (n > 0) return sum > 0.0 ? std::optional<double>(sum / n) : std::nullopt;
  }
  return std::nullopt;
}

// Draws soak.csv's samples into the two-panel PNG at `png`.
void PlotSoak(const std::map<std::string, std::vector<Sample>>& processes, double warmup_s,
              const std::string& png) {
  std::vector<std::string> names;
  for (const auto& entry : processes) names.push_back(entry.first);
  std::sort(names.begin(), names.end(), [](const std::string& a, const std::string& b) {
    return LegendRank(a) < LegendRank(b);
  });
  std::vector<learner::PlotSeries> rss, throughput;
  double t_hi = 0.0, rss_hi = 0.0, throughput_hi = 0.0;
  for (const std::string& name : names) {
    const std::vector<Sample>& samples = processes.at(name);
    learner::PlotSeries r{name, {}, {}};
    for (const Sample& s : samples) {
      r.points.emplace_back(s.t_s, s.rss_mb);
      t_hi = std::max(t_hi, s.t_s);
      rss_hi = std::max(rss_hi, s.rss_mb);
    }
    rss.push_back(std::move(r));
    const std::optional<double> reference = ReferenceThroughput(samples, warmup_s);
    if (!reference) continue;
    learner::PlotSeries t{name, {}, {}};
    for (const Sample& s : samples) {
      if (!s.throughput) continue;
      t.points.emplace_back(s.t_s, 100.0 * *s.throughput / *reference);
      if (s.t_s >= warmup_s) throughput_hi = std::max(throughput_hi, t.points.back().y);
    }
    throughput.push_back(std::move(t));
  }
  learner::PlotAxis x{"time (s)", std::max(t_hi, 1.0), {}};
  if (warmup_s > 0.0 && warmup_s < t_hi) x.notes.emplace_back(warmup_s, "warm-up");
  cv::Mat img(450, 1400, CV_8UC3, cv::Scalar(255, 255, 255));
  learner::DrawPanel(&img, {0, 0, 700, 450}, "resident memory (MB)", rss, x, 0.0,
                     std::max(1.0, 1.1 * rss_hi));
  learner::DrawPanel(&img, {700, 0, 700, 450}, "throughput (% of its mean after warm-up)",
                     throughput, x, 0.0, std::clamp(1.1 * throughput_hi, 110.0, kThroughputTopPct));
  learner::WritePng(img, png);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"socnav-soak-plot: bench/soak.sh's resident memory and throughput over time"};
  socnav::common::AddVersionFlag(&app, argv[0]);
  std::string csv, png;
  double warmup_s = 300.0;
  app.add_option("--csv", csv, "soak.csv written by bench/soak.sh")->required();
  app.add_option("--out", png, "the PNG to write")->required();
  app.add_option("--warmup-s", warmup_s,
                 "seconds of warm-up (marked; throughput reference after it)")
      ->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    PlotSoak(ReadSoakCsv(csv), warmup_s, png);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-soak-plot: %s\n", e.what());
    return 1;
  }
  std::printf("wrote %s\n", png.c_str());
  return 0;
}
