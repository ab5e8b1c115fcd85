#include "modelserver/prediction_study.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "common/names.h"
#include "common/text_file.h"
#include "modelserver/dataset.h"
#include "modelserver/early_stop.h"
#include "replay/log_codec.h"
#include "replay/sample.h"
#include "replay/segment_log.h"
#include "sim/encoders.h"

namespace socnav::modelserver {
namespace {

namespace fs = std::filesystem;
namespace F = torch::nn::functional;

// The paper's Table I: one mean squared error per representation.
constexpr double kPaperObstacleMapMse = 0.0032;
constexpr double kPaperAngleRangeMse = 0.0805;

// Where drawing the LSTM's scans as maps may count a bin as empty (RenderAngleRangeMaps draws
// every bin below 1, and a sigmoid never reaches 1).
constexpr double kEmptyThresholds[] = {0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.975, 0.99, 1.0};

// Timed forward passes repeat until this much time has passed.
constexpr double kMinTimingSeconds = 0.5;

// Rows per gradient-free LSTM pass over a split.
constexpr int64_t kLstmChunk = 1024;

// One k-step window: transitions start + 1 .. start + k of episode `episode` (an index into
// the episodes found).
struct Window {
  std::size_t episode = 0;
  uint32_t start = 0;
};

// One episode's transitions as table keys, transition t + 1 under index t.
struct EpisodeTransitions {
  replay::EpisodeKey key;
  std::vector<uint64_t> keys;
};

// SplitMix64's finalizer: spreads a hash and the seed over all bits.
uint64_t Mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Throws std::invalid_argument unless every option is in range.
void CheckOptions(const PredictionStudyOptions& o) {
  if (o.steps < 1 || o.max_sequences < 1 || o.max_epochs < 1 || o.patience < 1 ||
      o.min_epochs < 0 || o.lstm_hidden < 1 || !(o.lstm_lr > 0.0) || !(o.holdout_fraction > 0.0) ||
      !(o.test_fraction > 0.0) || !(o.holdout_fraction + o.test_fraction < 1.0)) {
    throw std::invalid_argument(
        "prediction study: steps, max_sequences, max_epochs, patience and lstm_hidden must be at "
        "least 1, min_epochs at least 0, lstm_lr positive, and the held-out and test fractions "
        "positive with a sum below 1");
  }
}

// Every episode of `table` with its transitions in step order (the episode store keeps each
// episode contiguous from record 0, so the n-th item of an episode is its transition n).
std::vector<EpisodeTransitions> EpisodesOf(const replay::EnvTable& table) {
  std::vector<EpisodeTransitions> episodes;
  std::unordered_map<replay::EpisodeKey, std::size_t, replay::EpisodeKeyHash> index;
  for (uint64_t key = 0; key < table.size(); ++key) {
    const replay::TransitionSample s = table.Get(key);
    const replay::EpisodeKey episode{s.actor, s.world, s.agent, s.episode};
    const auto [it, added] = index.emplace(episode, episodes.size());
    if (added) episodes.push_back({episode, {}});
    episodes[it->second].keys.push_back(key);
  }
  return episodes;
}

// The windows of each split, test first, then held-out, then train: episodes in the order of
// their seeded hash, each split taking whole episodes up to its fraction of the windows (at
// least one episode, and never so many that a later split gets none).
std::array<std::vector<Window>, 3> SplitByEpisode(const std::vector<Window>& windows,
                                                  const std::vector<EpisodeTransitions>& episodes,
                                                  const PredictionStudyOptions& options) {
  std::map<std::size_t, std::vector<Window>> by_episode;
  for (const Window& w : windows) by_episode[w.episode].push_back(w);
  if (by_episode.size() < 3) {
    throw std::runtime_error(fmt::format(
        "the {}-step sequences come from {} episode(s); a train, held-out and test split by "
        "episode needs at least 3",
        options.steps, by_episode.size()));
  }
  std::vector<std::pair<uint64_t, std::size_t>> order;
  for (const auto& entry : by_episode) {
    const uint64_t hash = replay::EpisodeKeyHash{}(episodes[entry.first].key);
    order.emplace_back(Mix(hash ^ Mix(options.seed)), entry.first);
  }
  std::sort(order.begin(), order.end());
  const double total = static_cast<double>(windows.size());
  const double targets[] = {options.test_fraction * total, options.holdout_fraction * total};
  std::array<std::vector<Window>, 3> splits;
  std::size_t next = 0;
  for (int split = 0; split < 2; ++split) {
    do {
      const std::vector<Window>& w = by_episode[order[next++].second];
      splits[split].insert(splits[split].end(), w.begin(), w.end());
    } while (static_cast<double>(splits[split].size()) < targets[split] &&
             order.size() - next > static_cast<std::size_t>(2 - split));
  }
  for (; next < order.size(); ++next) {
    const std::vector<Window>& w = by_episode[order[next].second];
    splits[2].insert(splits[2].end(), w.begin(), w.end());
  }
  return splits;
}

// The split of `windows`: their distinct transitions rebuilt as the replay's clients rebuild
// them (DatasetBuilder for maps, the angle-range encoder for scans), each once.
SequenceSplit BuildSplit(const std::vector<Window>& windows,
                         const std::vector<EpisodeTransitions>& episodes,
                         const replay::EnvTable& table, const config::Config& cfg,
                         const PredictionStudyOptions& options) {
  const int64_t k = options.steps;
  const uint32_t frames = cfg.map().frames();
  const uint32_t bins = cfg.encoder().angle_bins();
  SequenceSplit split;
  split.sequence_rows = torch::empty({static_cast<int64_t>(windows.size()), k}, torch::kLong);
  std::unordered_map<uint64_t, int64_t> row_of;
  std::vector<replay::TransitionSample> samples;
  std::vector<std::size_t> seen_episodes;
  auto rows = split.sequence_rows.accessor<int64_t, 2>();
  for (std::size_t s = 0; s < windows.size(); ++s) {
    const Window& w = windows[s];
    const EpisodeTransitions& e = episodes[w.episode];
    split.origins.push_back({e.key, w.start});
    if (seen_episodes.empty() || seen_episodes.back() != w.episode) {
      seen_episodes.push_back(w.episode);
    }
    for (int64_t j = 0; j < k; ++j) {
      const uint64_t key = e.keys[w.start + j];
      const auto [it, added] = row_of.emplace(key, static_cast<int64_t>(samples.size()));
      if (added) samples.push_back(table.Get(key));
      rows[s][j] = it->second;
    }
  }
  split.episodes = seen_episodes.size();
  split.maps = DatasetBuilder(cfg).Build(samples);

  const auto n = static_cast<int64_t>(samples.size());
  const sim::AngleRangeEncoder encoder(frames, bins, cfg.laser());
  split.scans = torch::empty({n, frames, bins});
  const torch::Tensor next = torch::empty({n, frames, bins});
  for (int64_t i = 0; i < n; ++i) {
    replay::RebuildObservations(samples[i], encoder, cfg.laser(), split.scans[i].data_ptr<float>(),
                                next[i].data_ptr<float>());
  }
  split.next_scans = next.select(1, frames - 1).contiguous();
  return split;
}

// Rows `rows` of the one-step transitions as world-model input.
WorldModelInput InputRows(const TransitionDataset& d, const torch::Tensor& rows) {
  return {d.stack.index_select(0, rows), d.velocity.index_select(0, rows),
          d.goal.index_select(0, rows), d.action.index_select(0, rows)};
}

// The minibatch loss of rows `rows` (int64) of a training split.
using BatchLossFn = std::function<torch::Tensor(const torch::Tensor& rows)>;

// Minibatch epochs over `rows` training rows in a seeded order until, after options.min_epochs,
// options.patience epochs in a row bring no `holdout_loss` below the best so far (or
// options.max_epochs); ends with the weights of the best epoch.
FitReport FitUntilConverged(torch::nn::Module& module, torch::optim::Optimizer& optimizer,
                            int64_t rows, int64_t batch_size, const BatchLossFn& batch_loss,
                            const std::function<double()>& holdout_loss,
                            const PredictionStudyOptions& options) {
  std::mt19937_64 rng(options.seed);
  FitReport report;
  report.rows = rows;
  report.holdout_loss.push_back(holdout_loss());
  double best = report.holdout_loss.front();
  std::vector<torch::Tensor> best_state = CloneState(module);
  int64_t stale_epochs = 0;
  std::vector<int64_t> order(rows);
  std::iota(order.begin(), order.end(), 0);
  while (report.epochs < options.max_epochs) {
    std::shuffle(order.begin(), order.end(), rng);
    module.train();
    double sum = 0.0;
    int64_t batches = 0;
    for (int64_t start = 0; start < rows; start += batch_size) {
      const int64_t end = std::min(rows, start + batch_size);
      const torch::Tensor batch =
          torch::tensor(std::vector<int64_t>(order.begin() + start, order.begin() + end));
      optimizer.zero_grad();
      const torch::Tensor loss = batch_loss(batch);
      loss.backward();
      optimizer.step();
      sum += loss.item<double>();
      ++batches;
    }
    ++report.epochs;
    report.train_loss.push_back(sum / static_cast<double>(batches));
    const double loss = holdout_loss();
    report.holdout_loss.push_back(loss);
    ++stale_epochs;
    if (loss < best) {
      best = loss;
      best_state = CloneState(module);
      report.best_epoch = report.epochs;
      stale_epochs = 0;
    }
    if (stale_epochs >= options.patience && report.epochs >= options.min_epochs) {
      report.converged = true;
      break;
    }
  }
  if (report.best_epoch != report.epochs) LoadState(module, best_state);
  module.eval();
  return report;
}

// Mean map term of the world-model loss over `split`'s transitions (no gradients).
double WorldModelHoldoutLoss(WorldModelImpl& model, const SequenceSplit& split) {
  torch::NoGradGuard no_grad;
  const TransitionDataset& d = split.maps;
  const int64_t n = d.size();
  double total = 0.0;
  for (int64_t start = 0; start < n; start += model.PredictChunk()) {
    const int64_t len = std::min(model.PredictChunk(), n - start);
    const torch::Tensor rows = torch::arange(start, start + len, torch::kLong);
    const WorldModelOutput out = model.forward(InputRows(d, rows));
    total += model.Loss(out, d.next_map.index_select(0, rows), d.reward.index_select(0, rows))
                 .map.item<double>() *
             static_cast<double>(len);
  }
  return total / static_cast<double>(n);
}

// The LSTM's next-scan predictions for `split`'s transitions at `rows`.
torch::Tensor PredictNextScans(AngleRangeLstmImpl& model, const SequenceSplit& split,
                               const torch::Tensor& rows) {
  const TransitionDataset& d = split.maps;
  return model.forward(split.scans.index_select(0, rows), d.velocity.index_select(0, rows),
                       d.goal.index_select(0, rows), d.action.index_select(0, rows));
}

// The LSTM's next-scan predictions for all of `split`'s transitions (no gradients).
torch::Tensor PredictAllNextScans(AngleRangeLstmImpl& model, const SequenceSplit& split) {
  torch::NoGradGuard no_grad;
  const int64_t n = split.maps.size();
  std::vector<torch::Tensor> parts;
  for (int64_t start = 0; start < n; start += kLstmChunk) {
    const int64_t len = std::min(kLstmChunk, n - start);
    parts.push_back(PredictNextScans(model, split, torch::arange(start, start + len)));
  }
  return torch::cat(parts);
}

// `scans` with every bin at or above `empty_from` set to 1 (empty).
torch::Tensor MarkEmpty(const torch::Tensor& scans, double empty_from) {
  return torch::where(scans.ge(empty_from), torch::ones_like(scans), scans);
}

// Angle-range scans [S, k, bins] drawn as maps [S, k, rows, cols] (uint8).
torch::Tensor RenderSequences(const torch::Tensor& scans, const config::Config& cfg) {
  const torch::Tensor maps = RenderAngleRangeMaps(scans.flatten(0, 1), cfg);
  return maps.view({scans.size(0), scans.size(1), maps.size(1), maps.size(2)});
}

// Of kEmptyThresholds, the one whose drawing of the LSTM's one-step predictions for `holdout`
// comes closest (MSE) to the true next maps.
double PickEmptyThreshold(AngleRangeLstmImpl& model, const SequenceSplit& holdout,
                          const config::Config& cfg) {
  const torch::Tensor predicted = PredictAllNextScans(model, holdout);
  const torch::Tensor truth = holdout.maps.next_map.to(torch::kFloat);
  double best_threshold = 1.0;
  double best_mse = std::numeric_limits<double>::infinity();
  for (const double threshold : kEmptyThresholds) {
    const torch::Tensor drawn = RenderAngleRangeMaps(MarkEmpty(predicted, threshold), cfg);
    const double mse = (drawn.to(torch::kFloat) - truth).pow(2).mean().item<double>();
    if (mse < best_mse) {
      best_mse = mse;
      best_threshold = threshold;
    }
  }
  return best_threshold;
}

// One-step transitions per second of `pass` over `rows` rows without gradients: one untimed
// pass, then passes until kMinTimingSeconds have gone by.
double TransitionsPerSecond(const std::function<void()>& pass, int64_t rows) {
  torch::NoGradGuard no_grad;
  pass();
  const auto start = std::chrono::steady_clock::now();
  int64_t passes = 0;
  double elapsed = 0.0;
  do {
    pass();
    ++passes;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  } while (elapsed < kMinTimingSeconds);
  return static_cast<double>(rows * passes) / elapsed;
}

// The first steps of `seq` as world-model input.
WorldModelInput FirstSteps(const MapSequence& seq) {
  return {seq.stack, seq.velocity, seq.goal, seq.actions.select(1, 0).contiguous()};
}

// A table row of per-step errors [k] and their mean.
PredictionRow MseRow(std::string model, std::string space, const torch::Tensor& step_mse,
                     std::optional<double> transitions_per_s = std::nullopt) {
  PredictionRow row{std::move(model), std::move(space), {}, 0.0, transitions_per_s, {}};
  const torch::Tensor values = step_mse.to(torch::kDouble).contiguous();
  row.step_mse.assign(values.data_ptr<double>(), values.data_ptr<double>() + values.numel());
  row.mean_mse = values.mean().item<double>();
  return row;
}

// The test sequences of the study in map space: their true maps and kinematic copies [S, k, rows,
// cols] (uint8).
struct MapTest {
  MapSequence sequences;
  torch::Tensor copy;
};

// An obstacle-map row of predicted maps [S, k, rows, cols]: their per-step MSE and MapMetrics.
PredictionRow MapRow(std::string model, const torch::Tensor& predicted, const MapTest& test,
                     std::optional<double> transitions_per_s = std::nullopt) {
  PredictionRow row = MseRow(std::move(model), "obstacle map",
                             StepwiseMse(predicted, test.sequences.targets), transitions_per_s);
  row.map_metrics = StepwiseMapMetrics(predicted, test.sequences.targets, test.copy);
  return row;
}

// Trains and evaluates one world-model architecture on the study's splits; adds its row.
FitReport StudyWorldModel(config::WorldModelArchitecture architecture,
                          const ExportedSequences& data, const MapTest& map_test,
                          const config::Config& cfg, const PredictionStudyOptions& options,
                          std::vector<PredictionRow>* rows) {
  torch::manual_seed(options.seed);
  WorldModelOptions model_options = WorldModelOptions::FromConfig(cfg);
  model_options.architecture = architecture;
  WorldModel model(model_options, cfg);
  const FitReport fit = TrainWorldModel(*model, data.train, data.holdout, cfg, options);
  const MapSequence& test = map_test.sequences;
  const torch::Tensor predicted = PredictMapSequence(*model, test);
  const WorldModelInput first = FirstSteps(test);
  const int64_t n = first.action.size(0);
  const double rate = TransitionsPerSecond(
      [&] {
        for (int64_t start = 0; start < n; start += model->PredictChunk()) {
          const int64_t len = std::min(model->PredictChunk(), n - start);
          model->forward({first.stack.narrow(0, start, len), first.velocity.narrow(0, start, len),
                          first.goal.narrow(0, start, len), first.action.narrow(0, start, len)});
        }
      },
      n);
  const bool configured = architecture == cfg.world_model().architecture();
  rows->push_back(MapRow("world model " + config::WorldModelArchitecture_Name(architecture) +
                             (configured ? " (config)" : ""),
                         predicted, map_test, rate));
  return fit;
}

// An error as the table shows it (the paper's four decimals; a ratio with nothing to count: —).
std::string FormatMse(double value) {
  return std::isnan(value) ? std::string("—") : fmt::format("{:.4f}", value);
}

// The mean of the finite values of `values` (NaN when there is none).
double FiniteMean(const std::vector<double>& values) {
  double sum = 0.0;
  int count = 0;
  for (const double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    ++count;
  }
  return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

// The MapMetrics beyond the MSE, as the tables name them, and how each reads one step.
struct MetricColumn {
  const char* markdown;
  const char* csv;
  double (*of)(const MapMetrics&);
};
constexpr MetricColumn kMetricColumns[] = {
    {"precision at 0.5", "precision", [](const MapMetrics& m) { return m.precision; }},
    {"recall at 0.5", "recall", [](const MapMetrics& m) { return m.recall; }},
    {"IoU at 0.5", "iou", [](const MapMetrics& m) { return m.iou; }},
    {"MSE on moving cells", "moving_mse", [](const MapMetrics& m) { return m.moving_mse; }}};

// The report's trainings with the names the tables give them.
std::array<std::pair<const char*, const FitReport*>, 3> Fits(const PredictionStudyReport& report) {
  return {{{"world model LEAN", &report.lean},
           {"world model SEED", &report.seed},
           {"angle-range LSTM", &report.lstm}}};
}

// One metric of `row` per step.
std::vector<double> MetricSteps(const PredictionRow& row, const MetricColumn& column) {
  std::vector<double> out;
  for (const MapMetrics& m : row.map_metrics) out.push_back(column.of(m));
  return out;
}

// The sizes of `split`.
SplitSize SizeOf(const SequenceSplit& split) {
  return {split.sequences(), split.episodes, split.maps.size()};
}

}  // namespace

MapSequence SequenceSplit::Maps() const {
  const int64_t s = sequence_rows.size(0);
  const int64_t k = sequence_rows.size(1);
  const torch::Tensor first = sequence_rows.select(1, 0).contiguous();
  const torch::Tensor all = sequence_rows.flatten();
  return {maps.stack.index_select(0, first), maps.velocity.index_select(0, first),
          maps.goal.index_select(0, first), maps.action.index_select(0, all).view({s, k, 2}),
          maps.next_map.index_select(0, all).view(
              {s, k, maps.next_map.size(1), maps.next_map.size(2)})};
}

AngleRangeSequence SequenceSplit::AngleRanges() const {
  const int64_t s = sequence_rows.size(0);
  const int64_t k = sequence_rows.size(1);
  const torch::Tensor first = sequence_rows.select(1, 0).contiguous();
  const torch::Tensor all = sequence_rows.flatten();
  return {scans.index_select(0, first), maps.velocity.index_select(0, first),
          maps.goal.index_select(0, first), maps.action.index_select(0, all).view({s, k, 2}),
          next_scans.index_select(0, all).view({s, k, next_scans.size(1)})};
}

std::unique_ptr<replay::EnvTable> ReadReplayLog(const std::string& replay_dir,
                                                const config::Config& cfg) {
  std::error_code ec;
  if (!fs::is_directory(replay_dir, ec)) {
    throw std::runtime_error(replay_dir + ": no such replay directory");
  }
  replay::TableOptions table_options;
  table_options.name = common::kEnvTable;
  table_options.max_items = UINT64_MAX;
  auto table =
      std::make_unique<replay::EnvTable>(table_options, cfg.laser().beams(), cfg.map().frames());
  replay::SegmentLogOptions log_options;
  log_options.directory = replay_dir;
  log_options.fsync = false;
  replay::RecoveryReport report;
  const uint32_t beams = cfg.laser().beams();
  replay::SegmentLog::Open(
      log_options,
      [&](const replay::LogPosition& where, std::string_view payload) {
        const std::string at =
            fmt::format("{} offset {}", replay::SegmentLog::SegmentPath(replay_dir, where.segment),
                        where.offset);
        try {
          if (replay::PeekPayloadKind(payload) != replay::PayloadKind::kStepBatch) return;
          const replay::StepBatch batch = replay::DecodeStepBatch(payload);
          for (const common::StepRecord& r : batch.records) {
            if (r.scan_mm.size() == beams) continue;
            throw std::runtime_error(fmt::format(
                "{}: scans of {} beams, the config's laser.beams is {}: the log was written with "
                "other laser settings; pass the config it was written with",
                at, r.scan_mm.size(), beams));
          }
          table->Insert(batch.records, where.segment);
        } catch (const replay::CodecError& e) {
          throw replay::CodecError(at + ": " + e.what());
        }
      },
      &report);
  if (report.segments == 0) {
    throw std::runtime_error(replay_dir + ": no replay segment files (segment-*.log)");
  }
  return table;
}

ExportedSequences ExportSequences(const replay::EnvTable& table, const config::Config& cfg,
                                  const PredictionStudyOptions& options) {
  CheckOptions(options);
  const std::vector<EpisodeTransitions> episodes = EpisodesOf(table);
  const auto k = static_cast<std::size_t>(options.steps);
  std::vector<Window> windows;
  std::size_t longest = 0;
  for (std::size_t e = 0; e < episodes.size(); ++e) {
    const std::size_t n = episodes[e].keys.size();
    longest = std::max(longest, n);
    for (std::size_t t = 0; t + k <= n; ++t) windows.push_back({e, static_cast<uint32_t>(t)});
  }
  if (windows.empty()) {
    throw std::runtime_error(fmt::format(
        "no episode has {} consecutive transitions (the longest of {} episodes has {}, {} "
        "transitions in all); record longer episodes or lower the number of steps",
        k, episodes.size(), longest, table.size()));
  }
  ExportedSequences out;
  out.transitions = table.size();
  out.episodes = episodes.size();
  out.windows = windows.size();
  if (windows.size() > static_cast<std::size_t>(options.max_sequences)) {
    std::mt19937_64 rng(options.seed);
    std::shuffle(windows.begin(), windows.end(), rng);
    windows.resize(options.max_sequences);
    std::sort(windows.begin(), windows.end(), [](const Window& a, const Window& b) {
      return std::pair(a.episode, a.start) < std::pair(b.episode, b.start);
    });
  }
  const std::array<std::vector<Window>, 3> splits = SplitByEpisode(windows, episodes, options);
  out.test = BuildSplit(splits[0], episodes, table, cfg, options);
  out.holdout = BuildSplit(splits[1], episodes, table, cfg, options);
  out.train = BuildSplit(splits[2], episodes, table, cfg, options);
  return out;
}

FitReport TrainWorldModel(WorldModelImpl& model, const SequenceSplit& train,
                          const SequenceSplit& holdout, const config::Config& cfg,
                          const PredictionStudyOptions& options) {
  torch::optim::Adam optimizer(model.parameters(),
                               torch::optim::AdamOptions(cfg.world_model().lr()));
  const TransitionDataset& d = train.maps;
  return FitUntilConverged(
      model, optimizer, d.size(), cfg.world_model().batch_size(),
      [&](const torch::Tensor& rows) {
        const WorldModelOutput out = model.forward(InputRows(d, rows));
        return model.Loss(out, d.next_map.index_select(0, rows), d.reward.index_select(0, rows))
            .total;
      },
      [&] { return WorldModelHoldoutLoss(model, holdout); }, options);
}

FitReport TrainAngleRangeLstm(AngleRangeLstmImpl& model, const SequenceSplit& train,
                              const SequenceSplit& holdout, const config::Config& cfg,
                              const PredictionStudyOptions& options) {
  torch::optim::Adam optimizer(model.parameters(), torch::optim::AdamOptions(options.lstm_lr));
  return FitUntilConverged(
      model, optimizer, train.maps.size(), cfg.world_model().batch_size(),
      [&](const torch::Tensor& rows) {
        return F::mse_loss(PredictNextScans(model, train, rows),
                           train.next_scans.index_select(0, rows));
      },
      [&] {
        return F::mse_loss(PredictAllNextScans(model, holdout), holdout.next_scans).item<double>();
      },
      options);
}

PredictionStudyReport RunPredictionStudy(const config::Config& cfg, const std::string& replay_dir,
                                         const PredictionStudyOptions& options) {
  CheckOptions(options);
  const std::unique_ptr<replay::EnvTable> table = ReadReplayLog(replay_dir, cfg);
  ExportedSequences data;
  try {
    data = ExportSequences(*table, cfg, options);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(replay_dir + ": " + e.what());
  }
  PredictionStudyReport report;
  report.replay_dir = replay_dir;
  report.options = options;
  report.configured_architecture = cfg.world_model().architecture();
  report.transitions = data.transitions;
  report.episodes = data.episodes;
  report.windows = data.windows;
  report.train = SizeOf(data.train);
  report.holdout = SizeOf(data.holdout);
  report.test = SizeOf(data.test);

  const EgoMotion ego(cfg.sim(), cfg.map());
  MapTest map_test{data.test.Maps(), {}};
  const torch::Tensor newest = map_test.sequences.stack.select(1, cfg.map().frames() - 1);
  map_test.copy = ego.KinematicCopy(newest, map_test.sequences.velocity, map_test.sequences.goal,
                                    map_test.sequences.actions);
  const AngleRangeSequence scan_test = data.test.AngleRanges();
  report.lean = StudyWorldModel(config::LEAN, data, map_test, cfg, options, &report.rows);
  report.seed = StudyWorldModel(config::SEED, data, map_test, cfg, options, &report.rows);

  torch::manual_seed(options.seed);
  AngleRangeLstmOptions lstm_options = AngleRangeLstmOptions::FromConfig(cfg);
  lstm_options.hidden = options.lstm_hidden;
  AngleRangeLstm lstm(lstm_options);
  report.lstm = TrainAngleRangeLstm(*lstm, data.train, data.holdout, cfg, options);
  const torch::Tensor predicted_scans =
      PredictAngleRangeSequence(*lstm, scan_test, ego, cfg.laser());
  const double lstm_rate = TransitionsPerSecond(
      [&] {
        for (int64_t start = 0; start < scan_test.scans.size(0); start += kLstmChunk) {
          const int64_t len = std::min(kLstmChunk, scan_test.scans.size(0) - start);
          lstm->forward(scan_test.scans.narrow(0, start, len),
                        scan_test.velocity.narrow(0, start, len),
                        scan_test.goal.narrow(0, start, len),
                        scan_test.actions.select(1, 0).narrow(0, start, len));
        }
      },
      scan_test.scans.size(0));
  report.rows.push_back(MseRow("angle-range LSTM", "angle range",
                               StepwiseMse(predicted_scans, scan_test.targets), lstm_rate));
  report.render_empty_from = PickEmptyThreshold(*lstm, data.holdout, cfg);
  const torch::Tensor drawn =
      RenderSequences(MarkEmpty(predicted_scans, report.render_empty_from), cfg);
  report.rows.push_back(MapRow(
      fmt::format("angle-range LSTM drawn as maps (bins >= {} empty)", report.render_empty_from),
      drawn, map_test));
  report.rows.push_back(MapRow("true angle-range scans drawn as maps (reference)",
                               RenderSequences(scan_test.targets, cfg), map_test));
  const torch::Tensor& targets = map_test.sequences.targets;
  report.rows.push_back(MapRow("empty map (reference)", torch::zeros_like(targets), map_test));
  report.rows.push_back(MapRow("newest map as it is (reference)",
                               newest.unsqueeze(1).expand_as(targets).contiguous(), map_test));
  report.rows.push_back(MapRow("kinematic copy: newest map moved by the ego motion (reference)",
                               map_test.copy, map_test));
  report.rows.push_back({"paper Table I: obstacle map (one number)",
                         "not stated",
                         {},
                         kPaperObstacleMapMse,
                         std::nullopt,
                         {}});
  report.rows.push_back({"paper Table I: angle range (one number)",
                         "not stated",
                         {},
                         kPaperAngleRangeMse,
                         std::nullopt,
                         {}});
  return report;
}

std::string FormatPredictionMarkdown(const PredictionStudyReport& report) {
  const PredictionStudyOptions& o = report.options;
  std::string md = fmt::format(
      "# Table I: laser representation for prediction\n\n"
      "Replay log `{}`: {} transitions in {} episodes, {} windows of {} steps, {} kept (seed "
      "{}). Split by episode: train {} sequences / {} episodes / {} transitions, held-out {} / "
      "{} / {}, test {} / {} / {}.\n\n"
      "{}-step open-loop prediction of the test sequences under the recorded actions, each "
      "model feeding its own predictions back; mean squared error per step in each model's own "
      "space (obstacle maps 0/1 against predicted occupancy probabilities; angle-range scans in "
      "[0, 1]). Transitions/s: timed one-step forward passes over the test sequences' first "
      "steps, no gradients.\n\n",
      report.replay_dir, report.transitions, report.episodes, report.windows, o.steps,
      report.train.sequences + report.holdout.sequences + report.test.sequences, o.seed,
      report.train.sequences, report.train.episodes, report.train.transitions,
      report.holdout.sequences, report.holdout.episodes, report.holdout.transitions,
      report.test.sequences, report.test.episodes, report.test.transitions, o.steps);
  md += "| model | space |";
  for (int64_t step = 1; step <= o.steps; ++step) md += fmt::format(" step {} |", step);
  md += " mean | transitions/s |\n|---|---|";
  for (int64_t step = 0; step <= o.steps; ++step) md += "---:|";
  md += "---:|\n";
  for (const PredictionRow& row : report.rows) {
    md += fmt::format("| {} | {} |", row.model, row.space);
    for (int64_t step = 0; step < o.steps; ++step) {
      md += row.step_mse.empty() ? " — |" : " " + FormatMse(row.step_mse[step]) + " |";
    }
    md += fmt::format(
        " {} | {} |\n", FormatMse(row.mean_mse),
        row.transitions_per_s ? fmt::format("{:.0f}", *row.transitions_per_s) : std::string());
  }
  md += fmt::format(
      "\nThe paper reports one mean squared error per representation over its five-step "
      "rollouts (obstacle map 0.0032, angle range 0.0805), neither per step nor the space it "
      "was measured in. \"Drawn as maps\": the LSTM's scans through RenderAngleRangeMaps, a "
      "bin counting as empty from {} on (the threshold of {{{}}} with the lowest map-space MSE on "
      "the held-out split's one-step predictions). The true scans drawn the same way show what "
      "the angle-range representation itself loses in map space; the empty map is the error "
      "of predicting no obstacle at all, the newest map as it is that of predicting no change, "
      "and the kinematic copy (the newest map moved by the ego motion the recorded actions "
      "compute, one nearest warp per step by the composed motions) that of a world where "
      "nothing but the robot moves: static obstacles land where they are, moving ones stay "
      "frozen. A learned model earns its keep by beating the copy.\n\n",
      report.render_empty_from,
      fmt::join(std::begin(kEmptyThresholds), std::end(kEmptyThresholds), ", "));
  // Every obstacle-map row is measured against the same copy, so any of them has the fraction.
  std::vector<double> moving_fraction;
  for (const PredictionRow& row : report.rows) {
    if (row.map_metrics.empty()) continue;
    for (const MapMetrics& m : row.map_metrics) moving_fraction.push_back(m.moving_fraction);
    break;
  }
  md += fmt::format(
      "## Occupied and moving cells\n\nMSE rewards predicting nothing on sparse maps, so the "
      "obstacle-map rows also show precision, recall and IoU of the occupied cells (predicted "
      "occupied: probability >= 0.5), and the MSE on the moving cells: those where the "
      "kinematic copy and the true map differ (of all test cells, per step: {:.4f}). That is "
      "what the model exists to predict; the copy's own error there is 1 by construction, and "
      "its MSE over all cells is that fraction. —: nothing to count (e.g. the empty map "
      "predicts no occupied cell).\n\n| model | figure |",
      fmt::join(moving_fraction, ", "));
  for (int64_t step = 1; step <= o.steps; ++step) md += fmt::format(" step {} |", step);
  md += " mean |\n|---|---|";
  for (int64_t step = 0; step <= o.steps; ++step) md += "---:|";
  md += "\n";
  for (const PredictionRow& row : report.rows) {
    if (row.map_metrics.empty()) continue;
    for (const MetricColumn& column : kMetricColumns) {
      const std::vector<double> steps = MetricSteps(row, column);
      md += fmt::format("| {} | {} |", row.model, column.markdown);
      for (const double v : steps) md += " " + FormatMse(v) + " |";
      md += " " + FormatMse(FiniteMean(steps)) + " |\n";
    }
  }
  md += "\n";
  md += fmt::format(
      "## Training\n\nEach model on the train split's one-step transitions (Adam, minibatches "
      "of world_model.batch_size; world models at world_model.lr and their weighted loss, the "
      "LSTM at {} with the MSE of the next scan) to convergence: after at least {} epochs, "
      "until {} epochs in a row bring no new best held-out loss (any lower value counts; at "
      "most {} epochs), keeping the best epoch's weights. Each epoch's losses: "
      "table1_training.csv.\n\n"
      "| model | train transitions | epochs | best epoch | converged | held-out loss before | "
      "best held-out loss |\n|---|---:|---:|---:|---|---:|---:|\n",
      o.lstm_lr, o.min_epochs, o.patience, o.max_epochs);
  for (const auto& [name, fit] : Fits(report)) {
    md += fmt::format("| {} | {} | {} | {} | {} | {:.6g} | {:.6g} |\n", name, fit->rows,
                      fit->epochs, fit->best_epoch, fit->converged ? "yes" : "no (max epochs)",
                      fit->holdout_loss.front(), fit->best_holdout_loss());
  }
  return md;
}

std::string FormatPredictionCsv(const PredictionStudyReport& report) {
  std::string csv = "model,space,metric";
  for (int64_t step = 1; step <= report.options.steps; ++step) {
    csv += fmt::format(",step_{}", step);
  }
  csv += ",mean,transitions_per_s\n";
  for (const PredictionRow& row : report.rows) {
    csv += fmt::format("{},{},mse", row.model, row.space);
    for (int64_t step = 0; step < report.options.steps; ++step) {
      csv += row.step_mse.empty() ? "," : fmt::format(",{:.6g}", row.step_mse[step]);
    }
    csv += fmt::format(
        ",{:.6g},{}\n", row.mean_mse,
        row.transitions_per_s ? fmt::format("{:.6g}", *row.transitions_per_s) : std::string());
    if (row.map_metrics.empty()) continue;
    for (const MetricColumn& column : kMetricColumns) {
      const std::vector<double> steps = MetricSteps(row, column);
      csv += fmt::format("{},{},{}", row.model, row.space, column.csv);
      for (const double v : steps) csv += fmt::format(",{:.6g}", v);
      csv += fmt::format(",{:.6g},\n", FiniteMean(steps));
    }
  }
  return csv;
}

std::string FormatTrainingCsv(const PredictionStudyReport& report) {
  std::string csv = "model,epoch,train_loss,holdout_loss,best\n";
  for (const auto& [name, fit] : Fits(report)) {
    for (std::size_t epoch = 0; epoch < fit->holdout_loss.size(); ++epoch) {
      csv += fmt::format(
          "{},{},{},{:.6g},{}\n", name, epoch,
          epoch > 0 ? fmt::format("{:.6g}", fit->train_loss.at(epoch - 1)) : std::string(),
          fit->holdout_loss[epoch], static_cast<int64_t>(epoch) == fit->best_epoch ? 1 : 0);
    }
  }
  return csv;
}

std::vector<std::string> WritePredictionTables(const PredictionStudyReport& report,
                                               const std::string& out_dir) {
  const fs::path dir(out_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(out_dir + ": cannot create: " + ec.message());
  common::WriteTextFile((dir / "table1.md").string(), FormatPredictionMarkdown(report));
  common::WriteTextFile((dir / "table1.csv").string(), FormatPredictionCsv(report));
  common::WriteTextFile((dir / "table1_training.csv").string(), FormatTrainingCsv(report));
  return {(dir / "table1.md").string(), (dir / "table1.csv").string(),
          (dir / "table1_training.csv").string()};
}

}  // namespace socnav::modelserver
