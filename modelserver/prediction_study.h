#pragma once
// The paper's Table I (its laser-representation ablation, Fig. 6): which representation of the
// laser makes the world transition easier to predict. Real k-step sequences are exported from a
// replay's segment log; the same records feed the obstacle-map world model (stacks rebuilt as
// the replay's clients do, replay::RebuildStacks through DatasetBuilder) and the angle-range
// LSTM (sim::AngleRangeEncoder). Each model trains on the one-step transitions of the train
// split until its held-out loss stops improving, then predicts the test split's sequences open
// loop under the recorded actions; the errors are compared per step in each model's own space
// and, with the LSTM's scans drawn as maps, in map space, next to the baselines a learned model
// must beat (the empty map, the newest map as it is, and the kinematic copy: the newest map moved
// by the known ego motion). Obstacle-map rows also carry precision, recall and IoU of the
// occupied cells and the error on the cells that moved (map_metrics.h). Sequences are split by
// episode, so no episode feeds two splits. Everything runs on the CPU (EgoMotion's tensors live
// there).

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "modelserver/angle_range_lstm.h"
#include "modelserver/ensemble.h"
#include "modelserver/map_metrics.h"
#include "modelserver/rollout.h"
#include "modelserver/world_model.h"
#include "replay/env_table.h"
#include "replay/episode_store.h"

namespace socnav::modelserver {

struct PredictionStudyOptions {
  int64_t steps = 5;               // k: open-loop prediction steps per sequence
  int64_t max_sequences = 2000;    // kept of all k-step windows (a seeded draw) before the split
  double holdout_fraction = 0.15;  // of the kept sequences, by whole episodes (at least one)
  double test_fraction = 0.15;     // likewise
  int64_t max_epochs = 200;        // bound on every model's training
  int64_t patience = 10;    // epochs in a row without a new best held-out loss that end a training
  int64_t min_epochs = 10;  // epochs every training runs before patience may end it
  double lstm_lr = 1e-3;    // the LSTM's Adam learning rate (the world model: world_model.lr)
  int64_t lstm_hidden = 256;  // AngleRangeLstmOptions::hidden
  uint64_t seed = 1;          // sequence draw, episode split, batch order, initial weights
};

// Where a sequence starts: its episode and record t, whose state the first prediction starts
// from; its k steps are the transitions t + 1 .. t + k.
struct SequenceOrigin {
  replay::EpisodeKey episode;
  uint32_t start = 0;
};

// One split: its sequences and their distinct one-step transitions, row-aligned in both
// representations (row i of maps, scans and next_scans is the same transition).
struct SequenceSplit {
  TransitionDataset maps;       // DatasetBuilder::Build of the transitions' replay samples
  torch::Tensor scans;          // float [N, frames, bins]: the angle-range state before each
  torch::Tensor next_scans;     // float [N, bins]: the newest angle-range scan after each
  torch::Tensor sequence_rows;  // int64 [S, k]: each sequence's transitions, in step order
  std::vector<SequenceOrigin> origins;  // [S]
  std::size_t episodes = 0;

  // Sequences in the split.
  int64_t sequences() const { return static_cast<int64_t>(origins.size()); }
  // The sequences as world-model items: the stack, velocity and goal before their first
  // transition, its k actions, and the newest map after each step as targets.
  MapSequence Maps() const;
  // The same sequences in the angle-range representation.
  AngleRangeSequence AngleRanges() const;
};

// A replay log's k-step sequences, split by episode.
struct ExportedSequences {
  uint64_t transitions = 0;  // in the log, each stored once
  uint64_t episodes = 0;     // with at least one transition
  uint64_t windows = 0;      // k-step windows found, before max_sequences
  SequenceSplit train;
  SequenceSplit holdout;
  SequenceSplit test;
};

// Reads every step batch of the segment log in `replay_dir` into an "env" table without a
// capacity bound, as the replay recovers (records stored once per step, episodes contiguous and
// ended by their terminal or truncated record). Like the replay's recovery it cuts a torn tail
// off the last segment, so read a log no replay is writing to. Throws std::runtime_error naming the
// directory when it is missing or holds no segment, or naming the segment when its scans do not
// have cfg.laser().beams readings; SegmentLogError / CodecError for unreadable files.
std::unique_ptr<replay::EnvTable> ReadReplayLog(const std::string& replay_dir,
                                                const config::Config& cfg);

// Every window of k = options.steps consecutive transitions inside one episode of `table`
// (keys 0 .. size - 1, none evicted), at most options.max_sequences of them drawn with
// options.seed, split by episode in the order of a seeded hash of the episode key (test first,
// then held-out, each up to its fraction of the kept sequences and at least one episode; the
// rest train). Throws std::runtime_error saying what is missing when no episode has k
// transitions or fewer than three episodes do; std::invalid_argument for options out of range.
ExportedSequences ExportSequences(const replay::EnvTable& table, const config::Config& cfg,
                                  const PredictionStudyOptions& options);

// How one training went.
struct FitReport {
  int64_t rows = 0;                  // one-step training transitions
  int64_t epochs = 0;                // run
  int64_t best_epoch = 0;            // whose weights were kept (0: the initial ones)
  bool converged = false;            // options.patience ended it before options.max_epochs
  std::vector<double> holdout_loss;  // before training, then after every epoch
  std::vector<double> train_loss;    // mean minibatch loss of every epoch
  // The held-out loss of the weights the model ended with.
  double best_holdout_loss() const { return holdout_loss.at(best_epoch); }
};

// Trains `model` with Adam at world_model.lr in minibatches of world_model.batch_size on the
// one-step transitions of `train` (WorldModelImpl::Loss, total), scoring `holdout`'s map term
// after every epoch (what Table I compares; the reward term, far larger, would decide the stop);
// runs to convergence: stops once at least options.min_epochs have run and the last
// options.patience brought no new best held-out loss (any lower value counts; no relative
// threshold), or after options.max_epochs, and ends with the best epoch's weights.
FitReport TrainWorldModel(WorldModelImpl& model, const SequenceSplit& train,
                          const SequenceSplit& holdout, const config::Config& cfg,
                          const PredictionStudyOptions& options);

// The same for the angle-range LSTM (Adam at options.lstm_lr, world_model.batch_size): loss the
// MSE of the predicted next scan against the true one, both in the encoder's [0, 1] space.
FitReport TrainAngleRangeLstm(AngleRangeLstmImpl& model, const SequenceSplit& train,
                              const SequenceSplit& holdout, const config::Config& cfg,
                              const PredictionStudyOptions& options);

// One row of the table: k-step MSE of one model (or reference) in one space.
struct PredictionRow {
  std::string model;
  std::string space;
  std::vector<double> step_mse;  // [k]; empty for the paper's rows (one number each)
  double mean_mse = 0.0;
  std::optional<double> transitions_per_s;  // timed one-step forward passes, no gradients
  // [k] for the obstacle-map rows against the test split's kinematic copy; empty otherwise.
  std::vector<MapMetrics> map_metrics;
};

// The size of one split.
struct SplitSize {
  int64_t sequences = 0;
  std::size_t episodes = 0;
  int64_t transitions = 0;  // distinct one-step transitions of its sequences
};

// What RunPredictionStudy computed.
struct PredictionStudyReport {
  std::string replay_dir;
  PredictionStudyOptions options;
  config::WorldModelArchitecture configured_architecture = config::LEAN;
  uint64_t transitions = 0;  // ExportedSequences' counts
  uint64_t episodes = 0;
  uint64_t windows = 0;
  SplitSize train;
  SplitSize holdout;
  SplitSize test;
  FitReport lean;
  FitReport seed;
  FitReport lstm;
  // The LSTM's predicted bins at or above this count as empty when drawn as maps: of a fixed
  // grid, the value with the lowest map-space MSE of the held-out split's one-step predictions.
  double render_empty_from = 1.0;
  std::vector<PredictionRow> rows;
};

// Reads the log, exports and splits the sequences, trains the LEAN and the SEED world models
// and the angle-range LSTM on the same transitions and evaluates all three on the test split.
// Throws what ReadReplayLog and ExportSequences throw.
PredictionStudyReport RunPredictionStudy(const config::Config& cfg, const std::string& replay_dir,
                                         const PredictionStudyOptions& options);

// The report as markdown: the table (a column per step and the mean, the paper's two numbers
// last), the obstacle-map rows' occupied-cell and moving-cell figures, then how each model
// trained.
std::string FormatPredictionMarkdown(const PredictionStudyReport& report);

// The table as CSV: model, space, metric, step_1 .. step_k, mean, transitions_per_s; a row per
// metric (mse, and for obstacle-map rows precision, recall, iou, moving_mse; nan where a ratio
// had nothing to count).
std::string FormatPredictionCsv(const PredictionStudyReport& report);

// Each training's curve as CSV: model, epoch, train_loss, holdout_loss (epoch 0: before
// training, no train loss), best (1 on the epoch whose weights were kept).
std::string FormatTrainingCsv(const PredictionStudyReport& report);

// Writes table1.md, table1.csv and table1_training.csv into `out_dir` (created if missing);
// returns their paths. Throws std::runtime_error naming the file or folder that cannot be
// written.
std::vector<std::string> WritePredictionTables(const PredictionStudyReport& report,
                                               const std::string& out_dir);

}  // namespace socnav::modelserver
