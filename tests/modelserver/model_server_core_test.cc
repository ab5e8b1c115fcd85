// The modelserver's DDS-free parts on a tiny world: env samples as training rows, imagined
// items, checkpoints, the quality report (1-step errors of the elites and the kinematic copy)
// and the Fig. 5 PNG.
#include "modelserver/model_server_core.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "common/weights/tensor_bundle.h"
#include "modelserver/checkpoint.h"
#include "modelserver/dataset.h"
#include "modelserver/imagined_items.h"
#include "modelserver/model_figure.h"
#include "replay/imagined_codec.h"
#include "replay/sample.h"
#include "sim/state_normalization.h"
#include "tests/support/identities.h"
#include "tests/support/scratch_dir.h"

namespace socnav::modelserver {
namespace {

namespace fs = std::filesystem;

// 16 x 32 maps of 3 frames at 0.25 m/px (4 m ahead, 8 m wide), 36 beams, ensemble of 2.
config::Config Tiny() {
  config::Config cfg;
  cfg.mutable_laser()->set_beams(36);
  cfg.mutable_map()->set_rows(16);
  cfg.mutable_map()->set_cols(32);
  cfg.mutable_map()->set_resolution_m(0.25);
  cfg.mutable_map()->set_frames(3);
  cfg.mutable_map()->set_dilation_px(1);
  cfg.mutable_world_model()->set_ensemble_size(2);
  cfg.mutable_world_model()->set_elites(1);
  cfg.mutable_world_model()->set_batch_size(4);
  cfg.mutable_world_model()->set_holdout_fraction(0.25);
  cfg.mutable_world_model()->add_encoder_channels(4);
  cfg.mutable_world_model()->add_encoder_channels(8);
  cfg.mutable_world_model()->set_convlstm_channels(4);
  cfg.mutable_mbpo()->set_warmup_steps(100);
  cfg.mutable_mbpo()->set_model_train_every(50);
  cfg.mutable_mbpo()->set_rollout_length_min(2);
  cfg.mutable_mbpo()->set_rollout_length_max(2);
  cfg.mutable_modelserver()->set_train_max_epochs(1);
  cfg.mutable_modelserver()->set_train_max_steps(2);
  return cfg;
}

WorldModelOptions TinyOptions(const config::Config& cfg) {
  WorldModelOptions o = WorldModelOptions::FromConfig(cfg);
  o.embed = 4;
  o.reward_hidden = 8;
  return o;
}

// A transition at `step` of an agent driving towards a wall 3 m ahead of its start (plus one
// noise beam per scan): frames max(0, step - 3) .. step, each pose 0.3 m further along x.
replay::TransitionSample HandMade(uint32_t step, std::mt19937& rng) {
  replay::TransitionSample s;
  s.key = 100 + step;
  s.step = step;
  std::uniform_int_distribution<int> beam(0, 35);
  for (uint32_t k = step >= 3 ? step - 3 : 0; k <= step; ++k) {
    replay::SampleFrame f;
    f.scan_mm.assign(36, 0);
    for (int b = 12; b < 24; ++b) f.scan_mm[b] = static_cast<uint16_t>(3000 - 300 * k);
    f.scan_mm[beam(rng)] = 1500;
    f.pose = {0.3f * static_cast<float>(k), 0.0f, 0.0f};
    s.frames.push_back(f);
  }
  s.obs_velocity = {0.5f, -0.3f};
  s.obs_goal = {3.0f, 1.0f};
  s.next_velocity = {0.55f, -0.2f};
  s.next_goal = {2.9f, 1.0f};
  s.action = {0.25f, -0.5f};
  s.reward = 0.125f * static_cast<float>(step);
  return s;
}

std::vector<replay::TransitionSample> HandMadeSamples(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<replay::TransitionSample> out;
  for (int i = 0; i < n; ++i) out.push_back(HandMade(1 + i % 5, rng));
  return out;
}

TEST(ModelServerDataset, RowsAreTheRebuiltStacksWithNormalizedState) {
  const config::Config cfg = Tiny();
  const DatasetBuilder builder(cfg);
  const std::vector<replay::TransitionSample> samples = HandMadeSamples(6, 1);
  const TransitionDataset d = builder.Build(samples);
  ASSERT_EQ(d.size(), 6);
  EXPECT_EQ(d.stack.sizes(), (std::vector<int64_t>{6, 3, 16, 32}));
  EXPECT_EQ(d.stack.scalar_type(), torch::kUInt8);
  EXPECT_EQ(d.next_map.sizes(), (std::vector<int64_t>{6, 16, 32}));
  EXPECT_EQ(d.velocity.sizes(), (std::vector<int64_t>{6, 2}));
  EXPECT_EQ(d.reward.sizes(), (std::vector<int64_t>{6}));

  const sim::ObstacleMapEncoder encoder(cfg.map(), cfg.laser());
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  std::vector<uint8_t> obs(3 * 16 * 32), next(3 * 16 * 32);
  for (int i = 0; i < 6; ++i) {
    replay::RebuildStacks(samples[i], encoder, cfg.laser(), obs.data(), next.data());
    const torch::Tensor want_obs = torch::from_blob(obs.data(), {3, 16, 32}, torch::kUInt8);
    const torch::Tensor want_next = torch::from_blob(next.data(), {3, 16, 32}, torch::kUInt8);
    EXPECT_TRUE(torch::equal(d.stack[i], want_obs)) << i;
    EXPECT_TRUE(torch::equal(d.next_map[i], want_next[2])) << i;
    EXPECT_GT(d.next_map[i].sum().item<int64_t>(), 0) << "the wall is in view";
    EXPECT_FALSE(torch::equal(d.next_map[i], d.stack[i][2])) << "the robot moved";
    const auto v = sim::NormalizeVelocity({0.5, -0.3}, limits);
    const auto g = sim::NormalizeGoal({3.0, 1.0});
    EXPECT_FLOAT_EQ(d.velocity[i][0].item<float>(), v[0]);
    EXPECT_FLOAT_EQ(d.velocity[i][1].item<float>(), v[1]);
    EXPECT_FLOAT_EQ(d.goal[i][0].item<float>(), g[0]);
    EXPECT_FLOAT_EQ(d.goal[i][1].item<float>(), g[1]);
    EXPECT_FLOAT_EQ(d.action[i][0].item<float>(), 0.25f);
    EXPECT_FLOAT_EQ(d.action[i][1].item<float>(), -0.5f);
    EXPECT_FLOAT_EQ(d.reward[i].item<float>(), samples[i].reward);
  }
  const StartStates starts = builder.Starts(samples);
  EXPECT_TRUE(torch::equal(starts.stack, d.stack));
  EXPECT_TRUE(torch::equal(starts.velocity, d.velocity));
  EXPECT_TRUE(torch::equal(starts.goal, d.goal));
}

TEST(ModelServerDataset, RejectsOtherEncodersAndBadScans) {
  config::Config cfg = Tiny();
  cfg.mutable_encoder()->set_kind(config::ANGLE_RANGE);
  EXPECT_THROW(DatasetBuilder{cfg}, std::invalid_argument);
  const DatasetBuilder builder(Tiny());
  std::vector<replay::TransitionSample> samples = HandMadeSamples(2, 2);
  samples[1].frames[0].scan_mm.resize(10);
  EXPECT_THROW(builder.Build(samples), std::invalid_argument);
}

TEST(ModelServerDataset, GatheredSamplesSplitIntoTrainingAndFreshByKey) {
  std::vector<replay::TransitionSample> samples(6);
  const std::vector<uint64_t> keys = {7, 3, 9, 3, 11, 7};  // 3 and 7 come again after the first 3
  for (std::size_t i = 0; i < samples.size(); ++i) samples[i].key = keys[i];
  const GatheredSamples split = SplitGathered(samples, 3);
  ASSERT_EQ(split.train.size(), 3u);
  EXPECT_EQ(split.train[0].key, 7u);
  EXPECT_EQ(split.train[2].key, 9u);
  ASSERT_EQ(split.fresh.size(), 1u);  // trained-on keys are no measure of prediction
  EXPECT_EQ(split.fresh[0].key, 11u);

  const GatheredSamples few = SplitGathered(std::vector<replay::TransitionSample>(2), 5);
  EXPECT_EQ(few.train.size(), 2u);
  EXPECT_TRUE(few.fresh.empty());
}

TEST(ModelServerItems, ItemsDecodeToTheRolloutsTensors) {
  torch::manual_seed(3);
  const config::Config cfg = Tiny();
  const Ensemble ensemble(cfg, TinyOptions(cfg), 5);
  const Rollout rollout(ensemble, cfg);
  const TransitionDataset d = DatasetBuilder(cfg).Build(HandMadeSamples(4, 3));
  const PolicyFn policy = [](const torch::Tensor& s, const torch::Tensor&, const torch::Tensor&) {
    return torch::full({s.size(0), 2}, 0.5f);
  };
  std::mt19937_64 rng(1);
  const ImaginedTransitions run = rollout.Run({d.stack, d.velocity, d.goal}, 2, policy, rng);
  ASSERT_GT(run.size(), 0);
  const replay::StackShape shape = StackShapeOf(cfg);
  EXPECT_EQ(shape.frames, 3u);
  EXPECT_EQ(shape.rows, 16u);
  EXPECT_EQ(shape.cols, 32u);
  const std::vector<replay::ImaginedItem> items = ToImaginedItems(run, shape, 7, 9);
  ASSERT_EQ(static_cast<int64_t>(items.size()), run.size());
  for (int64_t i = 0; i < run.size(); ++i) {
    EXPECT_EQ(items[i].model_version, 7u);
    EXPECT_EQ(items[i].policy_version, 9u);
    const replay::ImaginedTransitionData got = replay::DecodeImagined(shape, items[i].data);
    const auto bytes = [](const std::vector<uint8_t>& v) {
      return torch::tensor(std::vector<int64_t>(v.begin(), v.end())).to(torch::kUInt8);
    };
    EXPECT_TRUE(torch::equal(bytes(got.stack), run.stack[i].flatten())) << i;
    EXPECT_TRUE(torch::equal(bytes(got.next_stack), run.next_stack[i].flatten())) << i;
    const auto pair = [](const std::array<float, 2>& a) { return torch::tensor({a[0], a[1]}); };
    EXPECT_TRUE(torch::equal(pair(got.velocity), run.velocity[i])) << i;
    EXPECT_TRUE(torch::equal(pair(got.goal), run.goal[i])) << i;
    EXPECT_TRUE(torch::equal(pair(got.action), run.action[i])) << i;
    EXPECT_TRUE(torch::equal(pair(got.next_velocity), run.next_velocity[i])) << i;
    EXPECT_TRUE(torch::equal(pair(got.next_goal), run.next_goal[i])) << i;
    EXPECT_EQ(got.reward, run.reward[i].item<float>()) << i;
    EXPECT_EQ(got.terminal, run.terminal[i].item<bool>()) << i;
  }
}

TEST(ModelServerCore, FullTrainingTimeShareTrainsWheneverDue) {
  torch::manual_seed(4);
  config::Config cfg = Tiny();
  cfg.mutable_modelserver()->set_training_time_share(1.0);
  ModelServerCore core(cfg, TinyOptions(cfg), 11);
  const DatasetBuilder builder(cfg);
  core.Train(builder.Build(HandMadeSamples(8, 4)), 120);
  EXPECT_FALSE(core.Due(169, 0.0));
  EXPECT_TRUE(core.Due(170, 0.0));
}

TEST(ModelServerCore, TheFirstTrainingRunsItsOwnEpochsWithoutTheStepBound) {
  torch::manual_seed(4);
  config::Config cfg = Tiny();
  cfg.mutable_modelserver()->set_train_max_steps(1);
  cfg.mutable_modelserver()->set_first_train_max_epochs(3);
  ModelServerCore core(cfg, TinyOptions(cfg), 11);
  const DatasetBuilder builder(cfg);
  const TransitionDataset d = builder.Build(HandMadeSamples(8, 4));
  // 8 rows, 2 held out: 6 training rows in batches of 4 are 2 steps per epoch.
  const TrainingSummary first = core.Train(d, 120);
  EXPECT_EQ(first.report.epochs, (std::vector<int64_t>{3, 3}));
  EXPECT_EQ(first.report.steps, 2 * 3 * 2);
  const TrainingSummary later = core.Train(d, 200);
  EXPECT_EQ(later.report.steps, 2 * 1);
  EXPECT_EQ(later.report.epochs, (std::vector<int64_t>{1, 1}));

  // With patience the first training ends on the held-out loss, well before its bound.
  cfg.mutable_modelserver()->set_first_train_max_epochs(1000);
  cfg.mutable_modelserver()->set_holdout_patience(2);
  cfg.mutable_world_model()->set_lr(0.0);
  ModelServerCore patient(cfg, TinyOptions(cfg), 11);
  const TrainingSummary stopped = patient.Train(d, 120);
  EXPECT_EQ(stopped.report.epochs, (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(stopped.report.early_stopped, 2u);
}

TEST(ModelServerCore, TrainsWhenDueThenImaginesWithItsVersions) {
  torch::manual_seed(4);
  const config::Config cfg = Tiny();
  ModelServerCore core(cfg, TinyOptions(cfg), 11);
  EXPECT_FALSE(core.Due(99));
  EXPECT_TRUE(core.Due(100));
  EXPECT_FALSE(core.ready());
  const DatasetBuilder builder(cfg);
  const TransitionDataset d = builder.Build(HandMadeSamples(8, 4));
  const StartStates starts = builder.Starts(HandMadeSamples(3, 5));
  const PolicyFn policy = [](const torch::Tensor& s, const torch::Tensor&, const torch::Tensor&) {
    return torch::zeros({s.size(0), 2});
  };
  EXPECT_THROW(core.Imagine(starts, policy, 1, 120), std::logic_error);

  const TrainingSummary s = core.Train(d, 120);
  EXPECT_EQ(s.model_version, 1u);
  EXPECT_EQ(s.report.steps, 2 * 2);
  ASSERT_EQ(s.report.elites.size(), 1u);
  EXPECT_DOUBLE_EQ(s.holdout_loss, s.report.holdout_loss[s.report.elites[0]]);
  EXPECT_TRUE(core.ready());
  EXPECT_FALSE(core.Due(169));
  EXPECT_TRUE(core.Due(170));
  // training_time_share 0.5: the next training waits for as long as this one took in rollouts.
  EXPECT_FALSE(core.Due(170, 0.0));
  EXPECT_TRUE(core.Due(170, 1e6));

  const Imagined imagined = core.Imagine(starts, policy, 6, 120);
  EXPECT_EQ(imagined.rollout_length, 2u);
  ASSERT_GE(imagined.items.size(), 3u);
  EXPECT_LE(imagined.items.size(), 6u);
  for (const replay::ImaginedItem& item : imagined.items) {
    EXPECT_EQ(item.model_version, 1u);
    EXPECT_EQ(item.policy_version, 6u);
    EXPECT_EQ(item.data.size(), replay::EncodedImaginedSize(core.shape()));
  }
}

TEST(ModelServerCore, QualityReportsTheElitesAndTheKinematicCopysOneStepErrors) {
  torch::manual_seed(5);
  const config::Config cfg = Tiny();
  ModelServerCore core(cfg, TinyOptions(cfg), 12);
  const TransitionDataset d = DatasetBuilder(cfg).Build(HandMadeSamples(8, 6));
  core.Train(d, 100);
  WorldModelImpl& elite = *core.ensemble().member(core.ensemble().elites()[0]);
  torch::NoGradGuard no_grad;
  const WorldModelOutput out = elite.forward({d.stack, d.velocity, d.goal, d.action});
  const torch::Tensor p = out.next_map.squeeze(1);
  const torch::Tensor truth = d.next_map.to(torch::kFloat);
  // The copy by hand: the newest obs frame warped once by the step's ego motion.
  const EgoBatch ego = elite.ego_motion().Compute(d.velocity, d.goal, d.action);
  const torch::Tensor newest = d.stack.select(1, cfg.map().frames() - 1).unsqueeze(1);
  const torch::Tensor copy =
      EgoMotion::Warp(newest.to(torch::kFloat), ego.theta, true).squeeze(1).ge(0.5);
  const torch::Tensor moving = copy.ne(d.next_map.ge(1));
  ASSERT_GT(moving.sum().item<int64_t>(), 0) << "the noise beams move";

  const ModelQuality q = core.Quality(d);
  EXPECT_EQ(q.samples, d.size());
  EXPECT_NEAR(q.map_mse, (p - truth).pow(2).mean().item<double>(), 1e-6);
  EXPECT_NEAR(q.copy_mse, moving.to(torch::kDouble).mean().item<double>(), 1e-9);
  EXPECT_NEAR(q.moving_mse, (p - truth).pow(2).masked_select(moving).mean().item<double>(), 1e-6);
  EXPECT_NEAR(q.reward_mse, (out.reward - d.reward).pow(2).mean().item<double>(), 1e-5);
  const torch::Tensor occupied = d.next_map.ge(1);
  EXPECT_NEAR(q.copy_iou,
              (copy & occupied).sum().item<double>() / (copy | occupied).sum().item<double>(),
              1e-9);
  EXPECT_GT(q.map_mse, 0.0);
  EXPECT_THROW(core.Quality(d.Select(torch::zeros({0}, torch::kLong))), std::invalid_argument);
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(ModelServerCheckpoint, RoundTripIsBitExact) {
  torch::manual_seed(6);
  const config::Config cfg = Tiny();
  const fs::path dir = test_support::ClearedDir("modelserver", "ckpt");
  const std::string path = CheckpointPath(dir.string(), "checkpoints");
  EXPECT_EQ(path, (dir / "checkpoints" / "modelserver.bundle").string());
  ModelServerCore a(cfg, TinyOptions(cfg), 21);
  const TransitionDataset d = DatasetBuilder(cfg).Build(HandMadeSamples(8, 7));
  a.Train(d, 100);
  a.Train(d, 150);
  a.Save(path);

  ModelServerCore b(cfg, TinyOptions(cfg), 22);
  EXPECT_FALSE(torch::equal(b.ensemble().member(0)->parameters()[0],
                            a.ensemble().member(0)->parameters()[0]));
  b.Resume(path);
  EXPECT_EQ(b.model_version(), 2u);
  EXPECT_EQ(b.state().trained_at_env_inserts, 150u);
  EXPECT_EQ(b.state().holdout_loss, a.state().holdout_loss);
  EXPECT_GT(a.state().last_training_s, 0.0);
  EXPECT_EQ(b.state().last_training_s, a.state().last_training_s);
  // The restored training time still paces the next training against rollout time.
  EXPECT_FALSE(b.Due(220, 0.0));
  EXPECT_TRUE(b.Due(220, 1e6));
  EXPECT_EQ(b.ensemble().elites(), a.ensemble().elites());
  for (std::size_t m = 0; m < 2; ++m) {
    const auto pa = a.ensemble().member(m)->named_parameters();
    const auto pb = b.ensemble().member(m)->named_parameters();
    for (const auto& item : pa) EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << m;
  }
  const std::string again = (dir / "again.bundle").string();
  b.Save(again);
  EXPECT_EQ(ReadFile(path), ReadFile(again)) << "weights, Adam state, elites and version";

  config::Config other = Tiny();
  other.mutable_world_model()->set_ensemble_size(3);
  ModelServerCore c(other, TinyOptions(other), 23);
  const torch::Tensor before = c.ensemble().member(0)->parameters()[0].clone();
  try {
    c.Resume(path);
    ADD_FAILURE() << "a checkpoint of 2 members restored into 3";
  } catch (const common::weights::BundleError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_TRUE(torch::equal(before, c.ensemble().member(0)->parameters()[0]));
  EXPECT_EQ(c.model_version(), 0u);
  EXPECT_THROW(c.Resume((dir / "missing.bundle").string()), common::weights::BundleError);
  fs::remove_all(dir);
}

TEST(ModelServerCheckpoint, UnderSecurityItIsSignedWithItsOwnKeyAndOnlySignedOnesLoad) {
  torch::manual_seed(9);
  config::Config cfg = Tiny();
  const config::Config plain = cfg;
  cfg.mutable_dds()->mutable_security()->set_directory(
      test_support::MakeIdentities("modelserver", "signed_ids"));
  const fs::path dir = test_support::FreshDir("modelserver", "signed");
  const TransitionDataset d = DatasetBuilder(cfg).Build(HandMadeSamples(8, 7));
  ModelServerCore a(cfg, TinyOptions(cfg), 31);
  a.Train(d, 100);
  const std::string path = (dir / "signed.bundle").string();
  a.Save(path);
  EXPECT_EQ(
      common::weights::ReadFileBytes(path).rfind(std::string(common::weights::kSignedMagic), 0),
      0u);
  ModelServerCore b(cfg, TinyOptions(cfg), 32);
  b.Resume(path);
  EXPECT_EQ(b.model_version(), 1u);

  // A byte changed: refused naming the file, nothing restored.
  std::string bytes = common::weights::ReadFileBytes(path);
  bytes[bytes.size() / 2] ^= 0x01;
  const std::string tampered = (dir / "tampered.bundle").string();
  common::weights::WriteFileAtomically(bytes, tampered);
  ModelServerCore c(cfg, TinyOptions(cfg), 33);
  try {
    c.Resume(tampered);
    ADD_FAILURE() << "a tampered checkpoint loaded";
  } catch (const common::weights::BundleError& e) {
    EXPECT_NE(std::string(e.what()).find("bad signature"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(tampered), std::string::npos) << e.what();
  }
  EXPECT_EQ(c.model_version(), 0u);

  // One written without security is not signed: refused under it, loaded without it.
  ModelServerCore unsigned_writer(plain, TinyOptions(plain), 34);
  unsigned_writer.Train(d, 100);
  const std::string unsigned_path = (dir / "plain.bundle").string();
  unsigned_writer.Save(unsigned_path);
  try {
    c.Resume(unsigned_path);
    ADD_FAILURE() << "an unsigned checkpoint loaded under dds.security";
  } catch (const common::weights::BundleError& e) {
    EXPECT_NE(std::string(e.what()).find("is not signed"), std::string::npos) << e.what();
  }
  ModelServerCore plain_reader(plain, TinyOptions(plain), 35);
  plain_reader.Resume(unsigned_path);
  EXPECT_EQ(plain_reader.model_version(), 1u);
  fs::remove_all(dir);
}

TEST(ModelServerCore, AStopMidTrainingDiscardsTheRoundAndKeepsThePreviousModel) {
  torch::manual_seed(8);
  const config::Config cfg = Tiny();
  const fs::path dir = test_support::ClearedDir("modelserver", "stop");
  const std::string path = (dir / "before.bundle").string();
  const TransitionDataset d = DatasetBuilder(cfg).Build(HandMadeSamples(8, 9));
  ModelServerCore first(cfg, TinyOptions(cfg), 41);
  first.Train(d, 100);
  first.Save(path);

  // Limits no test could wait for: only the stop check ends this training.
  config::Config endless = Tiny();
  endless.mutable_modelserver()->set_train_max_epochs(100000);
  endless.mutable_modelserver()->set_train_max_steps(1000000);
  ModelServerCore core(endless, TinyOptions(endless), 42);
  core.Resume(path);
  int asked = 0;
  const TrainingSummary s = core.Train(d, 200, [&asked] { return ++asked > 3; });
  EXPECT_TRUE(s.discarded);
  EXPECT_TRUE(s.report.stopped);
  EXPECT_EQ(s.report.steps, 3) << "the stop is asked before every optimizer step";
  EXPECT_EQ(s.model_version, 1u);
  EXPECT_EQ(core.model_version(), 1u);
  EXPECT_EQ(core.state().trained_at_env_inserts, 100u);
  EXPECT_FALSE(core.Due(149));
  const std::string after = (dir / "after.bundle").string();
  core.Save(after);
  EXPECT_EQ(ReadFile(path), ReadFile(after)) << "weights, Adam state, elites and version";

  const TrainingSummary never = core.Train(d, 300, [] { return true; });
  EXPECT_TRUE(never.discarded);
  EXPECT_EQ(never.report.steps, 0);
  core.Save(after);
  EXPECT_EQ(ReadFile(path), ReadFile(after));
  fs::remove_all(dir);
}

uint32_t BigEndian(const std::string& s, std::size_t at) {
  uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<uint8_t>(s[at + i]);
  return v;
}

TEST(ModelServerFigure, WritesOneRowOfThreePanelsPerSample) {
  torch::manual_seed(7);
  const config::Config cfg = Tiny();
  ModelServerCore core(cfg, TinyOptions(cfg), 31);
  const TransitionDataset d = DatasetBuilder(cfg).Build(HandMadeSamples(8, 8));
  core.Train(d, 100);
  const std::vector<FigureSample> samples = core.FigureSamples(d, 3);
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[1].truth, std::vector<uint8_t>(d.next_map[1].data_ptr<uint8_t>(),
                                                   d.next_map[1].data_ptr<uint8_t>() + 16 * 32));
  const fs::path dir = test_support::ClearedDir("modelserver", "figure");
  const std::string path = (dir / "figures" / "model-1.png").string();
  WriteModelFigure(samples, core.shape(), path, 2);
  const std::string png = ReadFile(path);
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_EQ(BigEndian(png, 16), 3u * 32 * 2 + 4 * 2) << "width";
  EXPECT_EQ(BigEndian(png, 20), 3u * 16 * 2 + 4 * 2) << "height";

  std::vector<FigureSample> bad = samples;
  bad[2].predicted.pop_back();
  try {
    WriteModelFigure(bad, core.shape(), path, 2);
    ADD_FAILURE() << "a short prediction was drawn";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 2 predicted"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace socnav::modelserver
