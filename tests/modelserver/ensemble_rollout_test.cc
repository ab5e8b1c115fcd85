#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "modelserver/angle_range_lstm.h"
#include "modelserver/ensemble.h"
#include "modelserver/rollout.h"
#include "sim/encoders.h"
#include "sim/state_normalization.h"

namespace socnav::modelserver {
namespace {

// A tiny world: 16 x 32 maps of 3 frames, 2-level encoders.
config::Config Tiny() {
  config::Config cfg;
  cfg.mutable_map()->set_rows(16);
  cfg.mutable_map()->set_cols(32);
  cfg.mutable_map()->set_resolution_m(0.25);
  cfg.mutable_map()->set_frames(3);
  cfg.mutable_world_model()->set_ensemble_size(4);
  cfg.mutable_world_model()->set_elites(2);
  cfg.mutable_world_model()->set_batch_size(8);
  cfg.mutable_world_model()->set_holdout_fraction(0.25);
  cfg.mutable_world_model()->add_encoder_channels(4);
  cfg.mutable_world_model()->add_encoder_channels(8);
  cfg.mutable_world_model()->set_convlstm_channels(4);
  return cfg;
}

WorldModelOptions TinyOptions(const config::Config& cfg) {
  WorldModelOptions o = WorldModelOptions::FromConfig(cfg);
  o.embed = 4;
  o.reward_hidden = 8;
  return o;
}

TransitionDataset Synthetic(int64_t n) {
  TransitionDataset d;
  d.stack = torch::randint(0, 2, {n, 3, 16, 32}, torch::kUInt8);
  d.velocity = torch::rand({n, 2});
  d.goal = torch::rand({n, 2});
  d.action = torch::rand({n, 2}) * 2 - 1;
  d.reward = torch::randn({n});
  d.next_map = torch::randint(0, 2, {n, 16, 32}, torch::kUInt8);
  return d;
}

TEST(WorldModelEnsemble, BootstrapResamplesDifferAndElitesAreTheBestHeldOut) {
  torch::set_num_threads(1);
  torch::manual_seed(2);
  const config::Config cfg = Tiny();
  Ensemble ensemble(cfg, TinyOptions(cfg), 17);
  ASSERT_EQ(ensemble.size(), 4u);
  ASSERT_EQ(ensemble.modules().size(), 4u);
  const TransitionDataset data = Synthetic(40);
  const TrainReport report = ensemble.Train(data, {2, 3});
  EXPECT_EQ(report.steps, 4 * 3);

  ASSERT_EQ(ensemble.holdout_indices().size(), 10u);
  ASSERT_EQ(ensemble.train_indices().size(), 30u);
  std::set<int64_t> train(ensemble.train_indices().begin(), ensemble.train_indices().end());
  for (const int64_t i : ensemble.holdout_indices()) EXPECT_EQ(train.count(i), 0u);
  for (std::size_t m = 0; m < ensemble.size(); ++m) {
    const std::vector<int64_t>& b = ensemble.bootstrap(m);
    ASSERT_EQ(b.size(), 30u);
    for (const int64_t i : b) EXPECT_EQ(train.count(i), 1u);
    EXPECT_LT(std::set<int64_t>(b.begin(), b.end()).size(), b.size()) << "drawn with replacement";
    for (std::size_t k = 0; k < m; ++k) EXPECT_NE(b, ensemble.bootstrap(k));
  }

  const TransitionDataset held = data.Select(torch::tensor(ensemble.holdout_indices()));
  std::vector<double> losses;
  for (std::size_t m = 0; m < ensemble.size(); ++m) {
    losses.push_back(ensemble.Evaluate(m, held));
    EXPECT_NEAR(losses.back(), report.holdout_loss[m], 1e-4 * (1 + losses.back()));
  }
  std::vector<double> sorted = losses;
  std::sort(sorted.begin(), sorted.end());
  ASSERT_EQ(report.elites.size(), 2u);
  EXPECT_EQ(report.elites, ensemble.elites());
  EXPECT_DOUBLE_EQ(losses[report.elites[0]], sorted[0]);
  EXPECT_DOUBLE_EQ(losses[report.elites[1]], sorted[1]);

  // A second round draws fresh resamples.
  const std::vector<int64_t> first = ensemble.bootstrap(0);
  ensemble.Train(data, {1, 1});
  EXPECT_NE(first, ensemble.bootstrap(0));
}

TEST(WorldModelEnsemble, AStopEndsTrainingBeforeTheNextStepAndKeepsTheElites) {
  torch::set_num_threads(1);
  torch::manual_seed(3);
  const config::Config cfg = Tiny();
  Ensemble ensemble(cfg, TinyOptions(cfg), 18);
  const TransitionDataset data = Synthetic(40);
  ensemble.set_elites({3, 1});
  int asked = 0;
  // Member 0 alone could not finish: the sixth question, before its sixth step, says stop.
  const TrainReport report = ensemble.Train(data, {1000, 1000000}, [&asked] {
    ++asked;
    return asked == 6;
  });
  EXPECT_TRUE(report.stopped);
  EXPECT_EQ(asked, 6);
  EXPECT_EQ(report.steps, 5);
  EXPECT_EQ(report.elites, (std::vector<int64_t>{3, 1}));
  EXPECT_EQ(ensemble.elites(), (std::vector<int64_t>{3, 1}));
  EXPECT_TRUE(report.holdout_loss.empty()) << "no member was scored";

  const TrainReport full = ensemble.Train(data, {1, 2}, [] { return false; });
  EXPECT_FALSE(full.stopped);
  EXPECT_EQ(full.steps, 4 * 2);
  EXPECT_EQ(full.holdout_loss.size(), ensemble.size());
}

// Held-out losses of every member on the last Train call's held-out split.
std::vector<double> HeldOutLosses(const Ensemble& ensemble, const TransitionDataset& data) {
  const TransitionDataset held = data.Select(torch::tensor(ensemble.holdout_indices()));
  std::vector<double> out;
  for (std::size_t m = 0; m < ensemble.size(); ++m) out.push_back(ensemble.Evaluate(m, held));
  return out;
}

TEST(WorldModelEnsemble, HeldOutEarlyStopEndsAfterPatienceStaleEpochs) {
  torch::set_num_threads(1);
  torch::manual_seed(5);
  config::Config cfg = Tiny();
  cfg.mutable_world_model()->set_lr(0.0);  // nothing can improve: every epoch is stale
  Ensemble ensemble(cfg, TinyOptions(cfg), 19);
  const TransitionDataset data = Synthetic(40);
  const TrainReport report = ensemble.Train(data, {100, 1000000, 3});
  EXPECT_EQ(report.epochs, std::vector<int64_t>(4, 3));
  EXPECT_EQ(report.best_epoch, std::vector<int64_t>(4, 0));
  EXPECT_EQ(report.early_stopped, 4u);
  EXPECT_EQ(report.steps, 4 * 3 * 4) << "30 training rows in batches of 8: 4 steps per epoch";

  // Without patience the epoch bound ends it.
  const TrainReport bounded = ensemble.Train(data, {5, 1000000, 0});
  EXPECT_EQ(bounded.epochs, std::vector<int64_t>(4, 5));
  EXPECT_EQ(bounded.best_epoch, std::vector<int64_t>(4, 5));
  EXPECT_EQ(bounded.early_stopped, 0u);
  EXPECT_THROW(ensemble.Train(data, {5, 10, -1}), std::invalid_argument);
}

TEST(WorldModelEnsemble, EarlyStopKeepsEveryMembersBestWeightsNeverWorseThanBefore) {
  torch::set_num_threads(1);
  config::Config cfg = Tiny();
  cfg.mutable_world_model()->set_lr(5.0);  // every step overshoots: training makes it worse
  const TransitionDataset data = Synthetic(40);
  for (const int64_t patience : {0, 2}) {
    torch::manual_seed(6);
    Ensemble ensemble(cfg, TinyOptions(cfg), 20);
    // The held-out split follows the seed alone: a twin with the same seed shows it beforehand.
    Ensemble twin(cfg, TinyOptions(cfg), 20);
    twin.Train(data, {1, 1});
    const TransitionDataset held = data.Select(torch::tensor(twin.holdout_indices()));
    std::vector<double> before;
    for (std::size_t m = 0; m < ensemble.size(); ++m) before.push_back(ensemble.Evaluate(m, held));

    const TrainReport report = ensemble.Train(data, {6, 1000000, patience});
    ASSERT_EQ(ensemble.holdout_indices(), twin.holdout_indices());
    const std::vector<double> after = HeldOutLosses(ensemble, data);
    int worse = 0;
    for (std::size_t m = 0; m < ensemble.size(); ++m) {
      if (!(after[m] <= before[m] * (1 + 1e-6))) ++worse;  // NaN counts as worse
      if (patience > 0) {
        EXPECT_NEAR(after[m], report.holdout_loss[m], 1e-4 * (1 + after[m]));
        EXPECT_LE(report.epochs[m] - report.best_epoch[m], patience) << m;
        EXPECT_LE(after[m], before[m] * (1 + 1e-6)) << "member " << m << " kept its best weights";
      }
    }
    if (patience == 0) {
      EXPECT_GT(worse, 0) << "lr 5 must hurt someone, or this test shows nothing";
    }
  }
}

TEST(WorldModelEnsemble, PredictionUsesARandomEliteForEverySample) {
  torch::set_num_threads(1);
  torch::manual_seed(3);
  const config::Config cfg = Tiny();
  Ensemble ensemble(cfg, TinyOptions(cfg), 5);
  ensemble.set_elites({1, 3});
  EXPECT_THROW(ensemble.set_elites({4}), std::invalid_argument);
  const TransitionDataset d = Synthetic(64);
  const WorldModelInput in{d.stack, d.velocity, d.goal, d.action};
  const EgoBatch ego = ensemble.ego_motion().Compute(d.velocity, d.goal, d.action);
  std::mt19937_64 rng(1);
  const WorldModelOutput out = ensemble.Predict(in, ego, rng);
  torch::NoGradGuard no_grad;
  const torch::Tensor r1 = ensemble.member(1)->Predict(in, ego).reward;
  const torch::Tensor r3 = ensemble.member(3)->Predict(in, ego).reward;
  const torch::Tensor from1 = (out.reward - r1).abs().lt(1e-5);
  const torch::Tensor from3 = (out.reward - r3).abs().lt(1e-5);
  EXPECT_TRUE((from1 | from3).all().item<bool>());
  EXPECT_GT(from1.sum().item<int64_t>(), 10);
  EXPECT_GT(from3.sum().item<int64_t>(), 10);
}

TEST(WorldModelEnsemble, AnExplicitCpuDeviceTrainsAndPredictsAsTheDefault) {
  torch::set_num_threads(1);
  const config::Config cfg = Tiny();
  torch::manual_seed(7);
  const TransitionDataset data = Synthetic(40);
  torch::manual_seed(8);
  Ensemble plain(cfg, TinyOptions(cfg), 21);
  torch::manual_seed(8);
  Ensemble on_cpu(cfg, TinyOptions(cfg), 21, torch::Device(torch::kCPU));
  EXPECT_EQ(plain.device(), torch::Device(torch::kCPU));
  EXPECT_EQ(on_cpu.device(), torch::Device(torch::kCPU));
  for (std::size_t m = 0; m < on_cpu.size(); ++m) {
    for (const torch::Tensor& p : on_cpu.member(m)->parameters()) EXPECT_TRUE(p.device().is_cpu());
  }

  const TrainReport a = plain.Train(data, {2, 3});
  const TrainReport b = on_cpu.Train(data, {2, 3});
  EXPECT_EQ(a.holdout_loss, b.holdout_loss);
  EXPECT_EQ(a.elites, b.elites);
  const WorldModelInput in{data.stack, data.velocity, data.goal, data.action};
  const EgoBatch ego = plain.ego_motion().Compute(data.velocity, data.goal, data.action);
  std::mt19937_64 rng_a(4);
  std::mt19937_64 rng_b(4);
  const WorldModelOutput pa = plain.Predict(in, ego, rng_a);
  const WorldModelOutput pb = on_cpu.Predict(in, ego, rng_b);
  EXPECT_TRUE(pb.next_map.device().is_cpu());
  EXPECT_TRUE(torch::equal(pa.next_map, pb.next_map));
  EXPECT_TRUE(torch::equal(pa.current_map, pb.current_map));
  EXPECT_TRUE(torch::equal(pa.reward, pb.reward));
}

TEST(WorldModelEnsemble, ForwardIsPredictWithTheComputedEgoMotion) {
  torch::set_num_threads(1);
  torch::manual_seed(9);
  const config::Config cfg = Tiny();
  Ensemble ensemble(cfg, TinyOptions(cfg), 22, torch::Device(torch::kCPU));
  const TransitionDataset d = Synthetic(6);
  const WorldModelInput in{d.stack, d.velocity, d.goal, d.action};
  const EgoBatch ego = ensemble.ego_motion().Compute(d.velocity, d.goal, d.action);
  const EgoBatch moved = ego.To(torch::kCPU);
  EXPECT_TRUE(moved.theta.is_same(ego.theta)) << "no copy onto the device the tensors are on";
  EXPECT_TRUE(moved.progress.is_same(ego.progress));
  torch::NoGradGuard no_grad;
  WorldModelImpl& model = *ensemble.member(0);
  const WorldModelOutput forward = model.forward(in);
  const WorldModelOutput predicted = model.Predict(in, ego);
  EXPECT_TRUE(torch::equal(forward.next_map, predicted.next_map));
  EXPECT_TRUE(torch::equal(forward.current_map, predicted.current_map));
  EXPECT_TRUE(torch::equal(forward.reward, predicted.reward));
}

TEST(WorldModelRolloutLength, LinearBetweenStartAndEndClampedToMinMax) {
  config::MbpoConfig mbpo;
  mbpo.set_rollout_length_min(1);
  mbpo.set_rollout_length_max(5);
  mbpo.set_rollout_schedule_start(1000);
  mbpo.set_rollout_schedule_end(5000);
  EXPECT_EQ(RolloutLength(mbpo, 0), 1u);
  EXPECT_EQ(RolloutLength(mbpo, 1000), 1u);
  EXPECT_EQ(RolloutLength(mbpo, 2000), 2u);
  EXPECT_EQ(RolloutLength(mbpo, 3000), 3u);
  EXPECT_EQ(RolloutLength(mbpo, 4999), 4u);
  EXPECT_EQ(RolloutLength(mbpo, 5000), 5u);
  EXPECT_EQ(RolloutLength(mbpo, 1000000), 5u);
  mbpo.set_rollout_schedule_end(1000);  // a step schedule
  EXPECT_EQ(RolloutLength(mbpo, 999), 1u);
  EXPECT_EQ(RolloutLength(mbpo, 1000), 5u);
}

class WorldModelRollout : public ::testing::Test {
 protected:
  WorldModelRollout() : cfg_(Tiny()) {
    torch::set_num_threads(1);
    torch::manual_seed(4);
    ensemble_ = std::make_unique<Ensemble>(cfg_, TinyOptions(cfg_), 3);
  }

  // Start states standing still; goals 0.3 m ahead (arrives at once) or 5 m ahead.
  StartStates Start(const std::vector<bool>& near) const {
    const int64_t b = static_cast<int64_t>(near.size());
    StartStates s{torch::randint(0, 2, {b, 3, 16, 32}, torch::kUInt8), torch::zeros({b, 2}),
                  torch::zeros({b, 2})};
    s.velocity.select(1, 1).fill_(0.5);
    for (int64_t i = 0; i < b; ++i) {
      const std::array<float, 2> g = sim::NormalizeGoal({near[i] ? 0.3 : 5.0, 0.0});
      s.goal[i] = torch::tensor({g[0], g[1]});
    }
    return s;
  }

  // Every reward head predicts `value`.
  void SetReward(float value) {
    torch::NoGradGuard no_grad;
    for (std::size_t m = 0; m < ensemble_->size(); ++m) {
      auto params = ensemble_->member(m)->named_parameters();
      params["net.reward_head.2.weight"].zero_();
      params["net.reward_head.2.bias"].fill_(value);
    }
  }

  config::Config cfg_;
  std::unique_ptr<Ensemble> ensemble_;
};

// Stands still: a0 = -1 is v = 0, a1 = 0 is w = 0; checks it is given uint8 stacks.
torch::Tensor StandStill(const torch::Tensor& stack, const torch::Tensor& velocity,
                         const torch::Tensor&) {
  EXPECT_EQ(stack.scalar_type(), torch::kUInt8);
  torch::Tensor a = torch::zeros({velocity.size(0), 2});
  a.select(1, 0).fill_(-1.0f);
  return a;
}

TEST_F(WorldModelRollout, RolloutsStopAtArrivalAndStacksAreUint8) {
  SetReward(0.0f);
  const StartStates start = Start({true, false, true, false});
  std::mt19937_64 rng(2);
  const ImaginedTransitions t = Rollout(*ensemble_, cfg_).Run(start, 3, StandStill, rng);
  ASSERT_EQ(t.size(), 4 + 2 + 2);
  EXPECT_EQ(t.stack.scalar_type(), torch::kUInt8);
  EXPECT_EQ(t.next_stack.scalar_type(), torch::kUInt8);
  EXPECT_EQ(t.next_stack.sizes(), (std::vector<int64_t>{8, 3, 16, 32}));
  EXPECT_LE(t.next_stack.max().item<int64_t>(), 1);
  EXPECT_TRUE(t.start.slice(0, 0, 4).equal(torch::arange(4, torch::kLong)));
  EXPECT_TRUE(t.terminal.slice(0, 0, 4).equal(torch::tensor({true, false, true, false})));
  EXPECT_TRUE(t.arrived.equal(t.terminal));
  EXPECT_FALSE(t.collided.any().item<bool>());
  for (int64_t i = 4; i < t.size(); ++i) {
    EXPECT_EQ(t.start[i].item<int64_t>() % 2, 1) << "arrived rollouts produce nothing more";
    EXPECT_GE(t.step[i].item<int64_t>(), 1);
  }
  // Standing still, the history just shifts by one frame and the next state is the one after.
  EXPECT_TRUE(t.next_stack.slice(0, 0, 4).narrow(1, 0, 2).equal(start.stack.narrow(1, 1, 2)));
  EXPECT_TRUE(t.stack.slice(0, 4, 6).equal(t.next_stack.index_select(0, torch::tensor({1, 3}))));
  EXPECT_TRUE(t.goal.slice(0, 4, 6).allclose(t.next_goal.index_select(0, torch::tensor({1, 3}))));
}

TEST_F(WorldModelRollout, PredictedCollisionEndsTheRollout) {
  SetReward(-15.0f);  // below r_collision / 2 = -10
  std::mt19937_64 rng(2);
  const ImaginedTransitions t =
      Rollout(*ensemble_, cfg_).Run(Start({false, false}), 4, StandStill, rng);
  ASSERT_EQ(t.size(), 2);
  EXPECT_TRUE(t.collided.all().item<bool>());
  EXPECT_TRUE(t.terminal.all().item<bool>());
  SetReward(-5.0f);
  EXPECT_EQ(Rollout(*ensemble_, cfg_).Run(Start({false, false}), 4, StandStill, rng).size(), 8);
  // A stop before the third step ends both rollouts after two.
  int asked = 0;
  const ImaginedTransitions cut =
      Rollout(*ensemble_, cfg_).Run(Start({false, false}), 4, StandStill, rng, [&asked] {
        return ++asked > 2;
      });
  EXPECT_EQ(cut.size(), 4);
  EXPECT_EQ(asked, 3);
}

TEST_F(WorldModelRollout, MultiStepPredictionFeedsItsOwnMapsBack) {
  const StartStates s = Start({false, false});
  MapSequence seq{s.stack, s.velocity, s.goal, torch::zeros({2, 5, 2}),
                  torch::zeros({2, 5, 16, 32}, torch::kUInt8)};
  seq.actions.select(2, 0).fill_(-1.0f);
  const torch::Tensor pred = PredictMapSequence(*ensemble_->member(0), seq);
  EXPECT_EQ(pred.sizes(), (std::vector<int64_t>{2, 5, 16, 32}));
  const torch::Tensor mse = StepwiseMse(pred, seq.targets);
  EXPECT_EQ(mse.sizes(), (std::vector<int64_t>{5}));
  EXPECT_NEAR(mse[0].item<double>(), pred.select(1, 0).pow(2).mean().item<double>(), 1e-6);
}

TEST(WorldModelAngleRange, LstmShapesMoveAndRender) {
  torch::set_num_threads(1);
  torch::manual_seed(6);
  config::Config cfg;
  cfg.mutable_laser()->set_beams(90);
  cfg.mutable_encoder()->set_angle_bins(90);
  AngleRangeLstmOptions o = AngleRangeLstmOptions::FromConfig(cfg);
  o.hidden = 32;
  AngleRangeLstm model(o);
  const torch::Tensor scans = torch::ones({2, 10, 90});
  const torch::Tensor next =
      model->forward(scans, torch::rand({2, 2}), torch::rand({2, 2}), torch::zeros({2, 2}));
  EXPECT_EQ(next.sizes(), (std::vector<int64_t>{2, 90}));
  EXPECT_NE(model->named_parameters().find("lstm.weight_ih_l0"), nullptr);

  // One return straight ahead (middle bin) at 2 m; no motion keeps it, 0.5 m forward → 1.5 m.
  torch::Tensor one = torch::ones({1, 1, 90});
  one[0][0][45] = 0.5f;
  EXPECT_TRUE(MoveAngleRange(one, torch::zeros({1, 3}), cfg.laser()).allclose(one));
  const torch::Tensor moved = MoveAngleRange(one, torch::tensor({{0.5f, 0.0f, 0.0f}}), cfg.laser());
  EXPECT_NEAR(moved[0][0][45].item<float>(), 1.5f / 4.0f, 1e-3);  // bin centre 1° off axis
  EXPECT_EQ(moved.lt(1.0).sum().item<int64_t>(), 1);

  // Rendered like the encoder draws a scan with the same return.
  const torch::Tensor map = RenderAngleRangeMaps(one.squeeze(1), cfg);
  const sim::ObstacleMapEncoder encoder(
      [&] {
        config::MapConfig m = cfg.map();
        m.set_frames(1);
        return m;
      }(),
      cfg.laser());
  sim::ScanFrame frame{sim::Scan(90, 4.0f), {}};
  frame.ranges[45] = 2.0f;  // beam 45 of 90 sits in bin 45
  torch::Tensor want = torch::zeros({1, 80, 160}, torch::kUInt8);
  encoder.EncodeBinary({&frame}, want.data_ptr<uint8_t>());
  EXPECT_TRUE(map.equal(want));
  EXPECT_EQ(map.sum().item<int64_t>(), 9);

  // k-step prediction in angle-range space.
  const EgoMotion ego(cfg.sim(), cfg.map());
  const AngleRangeSequence seq{scans, torch::rand({2, 2}), torch::rand({2, 2}),
                               torch::zeros({2, 5, 2}), torch::ones({2, 5, 90})};
  const torch::Tensor pred = PredictAngleRangeSequence(*model, seq, ego, cfg.laser());
  EXPECT_EQ(pred.sizes(), (std::vector<int64_t>{2, 5, 90}));
  EXPECT_EQ(StepwiseMse(pred, seq.targets).sizes(), (std::vector<int64_t>{5}));
}

}  // namespace
}  // namespace socnav::modelserver
