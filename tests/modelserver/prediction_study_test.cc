// The Table I study (modelserver/prediction_study.h) on episodes recorded from sim::CrowdEnv with
// the smoke cluster config and a goal-seeking policy, written to a segment log as an actor's
// batches: the export matches RebuildStacks / RebuildObservations on the same records, the
// angle-range LSTM learns, the whole study writes its tables, and socnav-predict
// (SOCNAV_PREDICT_BIN) exits 0, 1 or 2 as documented.

#include "modelserver/prediction_study.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/config_loader.h"
#include "replay/log_codec.h"
#include "replay/sample.h"
#include "replay/segment_log.h"
#include "sim/crowd_env.h"
#include "sim/encoders.h"
#include "sim/scan_codec.h"
#include "sim/scripted_policy.h"
#include "sim/state_normalization.h"
#include "tests/support/child_process.h"
#include "tests/support/cluster_config.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/step_records.h"

namespace socnav::modelserver {
namespace {

using common::StepRecord;
using Episode = std::vector<StepRecord>;

constexpr uint32_t kActor = 3;
constexpr uint32_t kWorld = 1;

// The smoke cluster config with one angle bin per beam.
std::string ConfigText() {
  return test_support::SmokeClusterConfigText(SOCNAV_SOURCE_DIR) +
         "# socnav-overlay\nencoder { angle_bins: 90 }\n";
}

// ConfigText() parsed.
config::Config StudyConfig() { return common::ParseConfig(ConfigText(), "study config"); }

// The record an actor sends for agent `agent`'s observation `obs`.
StepRecord ToRecord(const sim::AgentObservation& obs, const config::Config& cfg, uint32_t agent,
                    uint64_t episode, uint32_t step) {
  return test_support::StepRecordOf(obs, cfg, kActor, kWorld, agent, episode, step);
}

// Every agent's records of `episodes` goal-seeking episodes, one vector per agent-episode.
std::vector<Episode> RecordEpisodes(const config::Config& cfg, int episodes) {
  sim::CrowdEnv env(cfg, 11);
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  std::vector<Episode> out;
  for (int e = 0; e < episodes; ++e) {
    env.Reset();
    const std::size_t first = out.size();
    for (uint32_t i = 0; i < env.num_agents(); ++i) {
      out.push_back({ToRecord(env.observation(i), cfg, i, e, 0)});
    }
    std::vector<sim::Velocity> commands(env.num_agents());
    while (!env.done()) {
      for (std::size_t i = 0; i < env.num_agents(); ++i) {
        commands[i] = sim::GoalSeekingCommand(env.observation(i), cfg.laser(), limits);
      }
      const std::vector<sim::AgentStep>& steps = env.Step(commands);
      for (uint32_t i = 0; i < steps.size(); ++i) {
        if (!steps[i].active) continue;
        Episode& agent = out[first + i];
        StepRecord r = ToRecord(steps[i].obs, cfg, i, e, agent.size());
        r.action = {static_cast<float>(2.0 * commands[i].v / cfg.sim().max_v() - 1.0),
                    static_cast<float>(commands[i].w / cfg.sim().max_w())};
        r.reward = static_cast<float>(steps[i].reward.total());
        r.terminal = steps[i].terminal;
        r.truncated = steps[i].truncated;
        agent.push_back(r);
      }
    }
  }
  return out;
}

// Writes `episodes` into a segment log in `dir` as one actor's batches of 4 records, the first
// batch sent twice (a resend the export must not count again).
void WriteLog(const std::string& dir, const std::vector<Episode>& episodes) {
  replay::SegmentLogOptions options;
  options.directory = dir;
  options.fsync = false;
  options.segment_bytes = 1 << 16;
  replay::RecoveryReport report;
  const auto log = replay::SegmentLog::Open(
      options, [](const replay::LogPosition&, std::string_view) {}, &report);
  uint64_t sequence = 0;
  std::string first_batch;
  for (const Episode& e : episodes) {
    for (std::size_t start = 0; start < e.size(); start += 4) {
      const Episode batch(e.begin() + start, e.begin() + std::min(e.size(), start + 4));
      const std::string payload = replay::EncodeStepBatch(kActor, ++sequence, batch);
      log->Append(payload);
      if (first_batch.empty()) {
        first_batch = payload;
        log->Append(first_batch);
      }
    }
  }
}

// Transition `k` of `episode` as the replay hands it out: records max(0, k - F) .. k.
replay::TransitionSample SampleOf(const Episode& episode, uint32_t k, uint32_t frames) {
  replay::TransitionSample s;
  s.step = k;
  for (uint32_t i = k > frames ? k - frames : 0; i <= k; ++i) {
    s.frames.push_back({episode[i].scan_mm, episode[i].pose});
  }
  s.obs_velocity = episode[k - 1].velocity;
  s.obs_goal = episode[k - 1].goal_local;
  s.next_velocity = episode[k].velocity;
  s.next_goal = episode[k].goal_local;
  s.action = episode[k].action;
  s.reward = episode[k].reward;
  return s;
}

// A copy of `bytes` as a uint8 tensor of `shape`.
torch::Tensor Bytes(std::vector<uint8_t> bytes, const std::vector<int64_t>& shape) {
  return torch::from_blob(bytes.data(), shape, torch::kUInt8).clone();
}

// The k-step windows inside the episodes: n records hold n - 1 transitions, so n - k windows.
int64_t CountWindows(const std::vector<Episode>& episodes, int64_t k) {
  int64_t windows = 0;
  for (const Episode& e : episodes) {
    windows += std::max<int64_t>(0, static_cast<int64_t>(e.size()) - k);
  }
  return windows;
}

class PredictionStudyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    torch::set_num_threads(1);
    cfg_ = new config::Config(StudyConfig());
    episodes_ = new std::vector<Episode>(RecordEpisodes(*cfg_, 2));
    log_dir_ = new std::string(test_support::FreshDir("prediction_study", "log").string());
    WriteLog(*log_dir_, *episodes_);
  }
  static void TearDownTestSuite() {
    delete cfg_;
    delete episodes_;
    delete log_dir_;
  }

  // The recorded episode a sequence comes from.
  static const Episode& EpisodeOf(const SequenceOrigin& origin) {
    for (const Episode& e : *episodes_) {
      if (e.front().agent == origin.episode.agent && e.front().episode == origin.episode.episode) {
        return e;
      }
    }
    throw std::out_of_range("no recorded episode for the origin");
  }

  static config::Config* cfg_;
  static std::vector<Episode>* episodes_;
  static std::string* log_dir_;
};

config::Config* PredictionStudyTest::cfg_ = nullptr;
std::vector<Episode>* PredictionStudyTest::episodes_ = nullptr;
std::string* PredictionStudyTest::log_dir_ = nullptr;

TEST_F(PredictionStudyTest, ExportMatchesRebuildStacksAndSplitsByEpisode) {
  const config::Config& cfg = *cfg_;
  const uint32_t frames = cfg.map().frames();
  const int64_t rows = cfg.map().rows();
  const int64_t cols = cfg.map().cols();
  const int64_t bins = cfg.encoder().angle_bins();
  PredictionStudyOptions options;
  options.steps = 3;
  const auto table = ReadReplayLog(*log_dir_, cfg);
  const ExportedSequences exported = ExportSequences(*table, cfg, options);

  // Every window once, the resent batch not counted again, every split present.
  std::size_t records = 0;
  for (const Episode& e : *episodes_) records += e.size();
  EXPECT_EQ(exported.transitions, records - episodes_->size());
  EXPECT_EQ(exported.episodes, episodes_->size());
  EXPECT_EQ(static_cast<int64_t>(exported.windows), CountWindows(*episodes_, options.steps));
  const SequenceSplit* splits[] = {&exported.train, &exported.holdout, &exported.test};
  int64_t sequences = 0;
  std::map<std::pair<uint32_t, uint64_t>, int> split_of_episode;
  for (int i = 0; i < 3; ++i) {
    ASSERT_GT(splits[i]->sequences(), 0) << "split " << i;
    sequences += splits[i]->sequences();
    for (const SequenceOrigin& o : splits[i]->origins) {
      const auto [it, added] =
          split_of_episode.emplace(std::pair(o.episode.agent, o.episode.episode), i);
      EXPECT_EQ(it->second, i) << "episode " << o.episode.episode << " of agent " << o.episode.agent
                               << " is in two splits";
    }
  }
  EXPECT_EQ(sequences, static_cast<int64_t>(exported.windows));

  // Each sequence against the encoders run here on the recorded records.
  const sim::ObstacleMapEncoder map_encoder(cfg.map(), cfg.laser());
  const sim::AngleRangeEncoder scan_encoder(frames, bins, cfg.laser());
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  std::vector<uint8_t> obs(frames * rows * cols);
  std::vector<uint8_t> next(obs.size());
  std::vector<float> obs_scans(frames * bins);
  std::vector<float> next_scans(obs_scans.size());
  int64_t occupied = 0;
  for (const SequenceSplit* split : splits) {
    const MapSequence maps = split->Maps();
    const AngleRangeSequence scans = split->AngleRanges();
    ASSERT_EQ(maps.targets.sizes(), (std::vector<int64_t>{split->sequences(), 3, rows, cols}));
    ASSERT_EQ(scans.targets.sizes(), (std::vector<int64_t>{split->sequences(), 3, bins}));
    for (int64_t s = 0; s < split->sequences(); ++s) {
      const SequenceOrigin& origin = split->origins[s];
      const Episode& episode = EpisodeOf(origin);
      const uint32_t t = origin.start;
      replay::RebuildStacks(SampleOf(episode, t + 1, frames), map_encoder, cfg.laser(), obs.data(),
                            next.data());
      EXPECT_TRUE(maps.stack[s].equal(Bytes(obs, {frames, rows, cols}))) << s;
      replay::RebuildObservations(SampleOf(episode, t + 1, frames), scan_encoder, cfg.laser(),
                                  obs_scans.data(), next_scans.data());
      EXPECT_TRUE(scans.scans[s].equal(torch::tensor(obs_scans).view({frames, bins}))) << s;
      const auto v =
          sim::NormalizeVelocity({episode[t].velocity[0], episode[t].velocity[1]}, limits);
      const auto g = sim::NormalizeGoal({episode[t].goal_local[0], episode[t].goal_local[1]});
      EXPECT_FLOAT_EQ(maps.velocity[s][0].item<float>(), v[0]);
      EXPECT_FLOAT_EQ(maps.velocity[s][1].item<float>(), v[1]);
      EXPECT_FLOAT_EQ(maps.goal[s][0].item<float>(), g[0]);
      EXPECT_FLOAT_EQ(maps.goal[s][1].item<float>(), g[1]);
      EXPECT_TRUE(scans.velocity[s].equal(maps.velocity[s]));
      for (int64_t j = 0; j < 3; ++j) {
        const StepRecord& taken = episode[t + 1 + j];
        EXPECT_EQ(maps.actions[s][j][0].item<float>(), taken.action[0]);
        EXPECT_EQ(maps.actions[s][j][1].item<float>(), taken.action[1]);
        EXPECT_TRUE(scans.actions[s][j].equal(maps.actions[s][j]));
        const replay::TransitionSample step = SampleOf(episode, t + 1 + j, frames);
        replay::RebuildStacks(step, map_encoder, cfg.laser(), obs.data(), next.data());
        const std::vector<uint8_t> newest(next.end() - rows * cols, next.end());
        EXPECT_TRUE(maps.targets[s][j].equal(Bytes(newest, {rows, cols}))) << s << " step " << j;
        replay::RebuildObservations(step, scan_encoder, cfg.laser(), obs_scans.data(),
                                    next_scans.data());
        const std::vector<float> newest_scan(next_scans.end() - bins, next_scans.end());
        EXPECT_TRUE(scans.targets[s][j].equal(torch::tensor(newest_scan))) << s << " step " << j;
      }
      occupied += maps.targets[s].sum().item<int64_t>();
    }
  }
  EXPECT_GT(occupied, 0) << "the recorded scans never see an obstacle: the comparison is empty";

  // The cap keeps exactly that many sequences.
  options.max_sequences = 20;
  const ExportedSequences capped = ExportSequences(*table, cfg, options);
  EXPECT_EQ(capped.train.sequences() + capped.holdout.sequences() + capped.test.sequences(), 20);
}

TEST_F(PredictionStudyTest, BadLogsAreNamed) {
  const config::Config& cfg = *cfg_;
  const std::string missing = (test_support::ClearedDir("prediction_study", "missing")).string();
  try {
    ReadReplayLog(missing, cfg);
    FAIL() << "a missing directory was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing + ": no such replay directory"), std::string::npos)
        << e.what();
  }
  const std::string empty = test_support::FreshDir("prediction_study", "empty").string();
  EXPECT_THROW(ReadReplayLog(empty, cfg), std::runtime_error);

  // Episodes of 3 records have 2 transitions: no 5-step window.
  const std::string short_dir = test_support::FreshDir("prediction_study", "short").string();
  std::vector<Episode> short_episodes;
  for (const Episode& e : *episodes_) short_episodes.push_back(Episode(e.begin(), e.begin() + 3));
  WriteLog(short_dir, short_episodes);
  try {
    RunPredictionStudy(cfg, short_dir, PredictionStudyOptions{});
    FAIL() << "a log without 5-step windows gave a study";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no episode has 5 consecutive transitions"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(short_dir), std::string::npos) << e.what();
  }

  config::Config other_laser = cfg;
  other_laser.mutable_laser()->set_beams(45);
  try {
    ReadReplayLog(*log_dir_, other_laser);
    FAIL() << "a log of 90 beams was read as 45";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("laser.beams is 45"), std::string::npos) << e.what();
  }
}

// An angle-range LSTM of options.lstm_hidden units (initial weights from `seed`) trained with
// `options` on the 3-step export of the log in `log_dir`, in minibatches of 16.
struct TrainedLstm {
  config::Config cfg;
  ExportedSequences data;
  AngleRangeLstm lstm{nullptr};
  FitReport fit;
};
TrainedLstm TrainLstm(const config::Config& base, const std::string& log_dir,
                      PredictionStudyOptions options, uint64_t seed) {
  TrainedLstm out{base, {}, nullptr, {}};
  out.cfg.mutable_world_model()->set_batch_size(16);
  options.steps = 3;
  const auto table = ReadReplayLog(log_dir, out.cfg);
  out.data = ExportSequences(*table, out.cfg, options);
  torch::manual_seed(seed);
  AngleRangeLstmOptions lstm_options = AngleRangeLstmOptions::FromConfig(out.cfg);
  lstm_options.hidden = options.lstm_hidden;
  out.lstm = AngleRangeLstm(lstm_options);
  out.fit = TrainAngleRangeLstm(*out.lstm, out.data.train, out.data.holdout, out.cfg, options);
  return out;
}

TEST_F(PredictionStudyTest, AngleRangeLstmLearnsAndKeepsItsBestEpoch) {
  PredictionStudyOptions options;
  options.max_epochs = 6;
  options.patience = 6;
  options.lstm_hidden = 32;
  const TrainedLstm trained = TrainLstm(*cfg_, *log_dir_, options, 3);
  const config::Config& cfg = trained.cfg;
  const ExportedSequences& data = trained.data;
  AngleRangeLstm lstm = trained.lstm;
  const FitReport& fit = trained.fit;

  EXPECT_EQ(fit.rows, data.train.maps.size());
  ASSERT_EQ(fit.epochs, 6);
  ASSERT_EQ(fit.train_loss.size(), 6u);
  ASSERT_EQ(fit.holdout_loss.size(), 7u);
  EXPECT_LT(fit.train_loss.back(), 0.5 * fit.train_loss.front());
  EXPECT_LT(fit.best_holdout_loss(), 0.5 * fit.holdout_loss.front());
  EXPECT_GE(fit.best_epoch, 1);
  // The model ends with the best epoch's weights.
  {
    torch::NoGradGuard no_grad;
    const TransitionDataset& d = data.holdout.maps;
    const torch::Tensor predicted = lstm->forward(data.holdout.scans, d.velocity, d.goal, d.action);
    EXPECT_NEAR((predicted - data.holdout.next_scans).pow(2).mean().item<double>(),
                fit.best_holdout_loss(), 1e-6);
  }

  // k-step predictions of the test split, in angle-range space and drawn as maps.
  const AngleRangeSequence test = data.test.AngleRanges();
  const torch::Tensor predicted =
      PredictAngleRangeSequence(*lstm, test, EgoMotion(cfg.sim(), cfg.map()), cfg.laser());
  const int64_t s = data.test.sequences();
  EXPECT_EQ(predicted.sizes(), (std::vector<int64_t>{s, 3, cfg.encoder().angle_bins()}));
  EXPECT_GE(predicted.min().item<float>(), 0.0f);
  EXPECT_LE(predicted.max().item<float>(), 1.0f);
  const torch::Tensor mse = StepwiseMse(predicted, test.targets);
  ASSERT_EQ(mse.sizes(), (std::vector<int64_t>{3}));
  EXPECT_LT(mse[0].item<double>(), fit.holdout_loss.front());
  EXPECT_EQ(RenderAngleRangeMaps(predicted.flatten(0, 1), cfg).sizes(),
            (std::vector<int64_t>{3 * s, cfg.map().rows(), cfg.map().cols()}));
}

TEST_F(PredictionStudyTest, TheStudyWritesTableOneWithAColumnPerStep) {
  PredictionStudyOptions options;
  options.steps = 3;
  options.max_sequences = 60;
  options.max_epochs = 2;
  options.patience = 1;
  options.lstm_hidden = 16;
  const PredictionStudyReport report = RunPredictionStudy(*cfg_, *log_dir_, options);
  EXPECT_EQ(report.train.sequences + report.holdout.sequences + report.test.sequences, 60);
  ASSERT_EQ(report.rows.size(), 10u);
  for (const PredictionRow& row : report.rows) {
    if (row.step_mse.empty()) continue;
    ASSERT_EQ(row.step_mse.size(), 3u) << row.model;
    for (const double v : row.step_mse) {
      EXPECT_TRUE(std::isfinite(v) && v >= 0.0 && v <= 1.0) << row.model << ": " << v;
    }
  }
  for (const FitReport* fit : {&report.lean, &report.seed, &report.lstm}) {
    EXPECT_GE(fit->epochs, 1);
    EXPECT_LE(fit->epochs, 2);
    EXPECT_EQ(fit->rows, report.train.transitions);
  }
  EXPECT_TRUE(report.rows[0].transitions_per_s.has_value());
  EXPECT_GT(*report.rows[0].transitions_per_s, 0.0);
  EXPECT_EQ(report.rows[0].model, "world model LEAN (config)");
  EXPECT_EQ(report.rows[1].model, "world model SEED");
  // Drawn as maps, the true angle-range scans (one bin per beam) are the true maps up to
  // rounding: both representations were built from the same records.
  const PredictionRow& drawn_truth = report.rows[4];
  const PredictionRow& empty = report.rows[5];
  ASSERT_EQ(drawn_truth.model, "true angle-range scans drawn as maps (reference)");
  ASSERT_EQ(empty.model, "empty map (reference)");
  EXPECT_GT(empty.mean_mse, 0.0);
  EXPECT_LT(drawn_truth.mean_mse, 0.05 * empty.mean_mse);
  // The baselines: the empty map predicts no occupied cell; the kinematic copy is wrong exactly
  // on the moving cells, so its MSE is their fraction and its error there 1.
  const PredictionRow& newest = report.rows[6];
  const PredictionRow& copy = report.rows[7];
  ASSERT_EQ(newest.model, "newest map as it is (reference)");
  ASSERT_EQ(copy.model, "kinematic copy: newest map moved by the ego motion (reference)");
  ASSERT_EQ(empty.map_metrics.size(), 3u);
  ASSERT_EQ(copy.map_metrics.size(), 3u);
  for (int step = 0; step < 3; ++step) {
    EXPECT_TRUE(std::isnan(empty.map_metrics[step].precision));
    EXPECT_DOUBLE_EQ(empty.map_metrics[step].recall, 0.0);
    EXPECT_NEAR(copy.step_mse[step], copy.map_metrics[step].moving_fraction, 1e-6);
    EXPECT_GT(copy.map_metrics[step].moving_fraction, 0.0) << "the recorded crowd moves";
    EXPECT_DOUBLE_EQ(copy.map_metrics[step].moving_mse, 1.0);
    EXPECT_GT(copy.map_metrics[step].iou, 0.0);
    ASSERT_EQ(newest.map_metrics.size(), 3u);
  }
  // The robot moves, so the copy beats the unmoved map, more so the further it has gone.
  EXPECT_LT(copy.step_mse[2], newest.step_mse[2]);
  EXPECT_DOUBLE_EQ(report.rows[8].mean_mse, 0.0032);
  EXPECT_DOUBLE_EQ(report.rows[9].mean_mse, 0.0805);

  const std::string out = test_support::ClearedDir("prediction_study", "out").string();
  const std::vector<std::string> files = WritePredictionTables(report, out);
  ASSERT_EQ(files, (std::vector<std::string>{out + "/table1.md", out + "/table1.csv",
                                             out + "/table1_training.csv"}));
  std::ifstream csv(files[1]);
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "model,space,metric,step_1,step_2,step_3,mean,transitions_per_s");
  int lines = 0;
  int iou_lines = 0;
  for (std::string line; std::getline(csv, line); ++lines) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 7) << line;
    if (line.find(",iou,") != std::string::npos) ++iou_lines;
  }
  // Seven obstacle-map rows of five metrics each, the LSTM's own row and the paper's two.
  EXPECT_EQ(iou_lines, 7);
  EXPECT_EQ(lines, 7 * 5 + 3);
  std::ifstream training(files[2]);
  std::getline(training, header);
  EXPECT_EQ(header, "model,epoch,train_loss,holdout_loss,best");
  int curve_lines = 0;
  int best_lines = 0;
  for (std::string line; std::getline(training, line); ++curve_lines) {
    if (line.back() == '1') ++best_lines;
  }
  EXPECT_EQ(curve_lines,
            static_cast<int>(report.lean.holdout_loss.size() + report.seed.holdout_loss.size() +
                             report.lstm.holdout_loss.size()));
  EXPECT_EQ(best_lines, 3);
  std::stringstream md;
  md << std::ifstream(files[0]).rdbuf();
  EXPECT_NE(md.str().find("| model | space | step 1 | step 2 | step 3 | mean | transitions/s |"),
            std::string::npos)
      << md.str();
  EXPECT_EQ(md.str().find("step 4"), std::string::npos);
  EXPECT_NE(md.str().find("| 0.0032 |"), std::string::npos);
  EXPECT_NE(md.str().find("| 0.0805 |"), std::string::npos);
  EXPECT_NE(md.str().find("one mean squared error per representation"), std::string::npos);
  EXPECT_NE(md.str().find("| kinematic copy: newest map moved by the ego motion (reference) | "
                          "MSE on moving cells | 1.0000 | 1.0000 | 1.0000 | 1.0000 |"),
            std::string::npos)
      << md.str();
}

TEST_F(PredictionStudyTest, TrainingRunsToConvergenceWithoutAThreshold) {
  PredictionStudyOptions options;
  options.max_epochs = 40;
  options.patience = 3;
  options.min_epochs = 8;
  options.lstm_hidden = 16;
  const FitReport fit = TrainLstm(*cfg_, *log_dir_, options, 5).fit;

  ASSERT_EQ(fit.holdout_loss.size(), static_cast<std::size_t>(fit.epochs + 1));
  EXPECT_GE(fit.epochs, options.min_epochs);
  // The kept epoch is the lowest held-out loss of the curve, and any lower loss is a new best.
  EXPECT_EQ(fit.best_holdout_loss(),
            *std::min_element(fit.holdout_loss.begin(), fit.holdout_loss.end()));
  const auto first_best =
      std::min_element(fit.holdout_loss.begin(), fit.holdout_loss.end()) - fit.holdout_loss.begin();
  EXPECT_EQ(fit.best_epoch, first_best);
  if (fit.converged) {
    // Stopped exactly `patience` epochs after the best, unless min_epochs held it longer.
    EXPECT_GE(fit.epochs - fit.best_epoch, options.patience);
    if (fit.epochs > options.min_epochs) {
      EXPECT_EQ(fit.epochs - fit.best_epoch, options.patience);
    }
  } else {
    EXPECT_EQ(fit.epochs, options.max_epochs);
  }
}

TEST_F(PredictionStudyTest, SocnavPredictExitCodes) {
  const std::string dir = test_support::FreshDir("prediction_study", "cli").string();
  const std::string config = dir + "/config.textproto";
  std::ofstream(config) << ConfigText();
  const auto run = [&](std::vector<std::string> args, const std::string& log) {
    args.insert(args.begin(), {SOCNAV_PREDICT_BIN, "--config", config});
    test_support::ChildProcess child(args, dir + "/" + log);
    const int code = test_support::ExitCode(child.Wait(std::chrono::seconds(240)));
    std::stringstream text;
    text << std::ifstream(dir + "/" + log).rdbuf();
    return std::pair(code, text.str());
  };

  const auto [ok, table] = run({"--replay-dir", *log_dir_, "--out", dir + "/out", "--k", "2",
                                "--max-sequences", "40", "--max-epochs", "1", "--patience", "1"},
                               "ok.log");
  EXPECT_EQ(ok, 0) << table;
  EXPECT_NE(table.find("| model | space | step 1 | step 2 | mean | transitions/s |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("wrote " + dir + "/out/table1.csv"), std::string::npos) << table;

  const auto [missing, missing_log] =
      run({"--replay-dir", dir + "/nowhere", "--out", dir + "/out"}, "missing.log");
  EXPECT_EQ(missing, 2) << missing_log;
  EXPECT_NE(missing_log.find(dir + "/nowhere"), std::string::npos) << missing_log;

  const auto [too_short, short_log] =
      run({"--replay-dir", *log_dir_, "--out", dir + "/out", "--k", "500"}, "short.log");
  EXPECT_EQ(too_short, 1) << short_log;
  EXPECT_NE(short_log.find("no episode has 500 consecutive transitions"), std::string::npos)
      << short_log;
}

}  // namespace
}  // namespace socnav::modelserver
