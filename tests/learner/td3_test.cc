#include "learner/td3.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "common/schedule.h"

namespace socnav::learner {
namespace {

namespace nn = torch::nn;
using common::nn::PolicyInput;

// Tiny networks on vector inputs: the 2D position rides in PolicyInput::goal.
class MlpActor : public common::nn::ActorNet {
 public:
  explicit MlpActor(int64_t hidden)
      : fc1_(register_module("fc1", nn::Linear(2, hidden))),
        fc2_(register_module("fc2", nn::Linear(hidden, hidden))),
        out_(register_module("out", nn::Linear(hidden, 2))) {}
  torch::Tensor Preactivation(const PolicyInput& s) override {
    return out_(torch::relu(fc2_(torch::relu(fc1_(s.goal)))));
  }

 private:
  nn::Linear fc1_, fc2_, out_;
};

class MlpCritic : public common::nn::CriticNet {
 public:
  explicit MlpCritic(int64_t hidden)
      : fc1_(register_module("fc1", nn::Linear(4, hidden))),
        fc2_(register_module("fc2", nn::Linear(hidden, hidden))),
        out_(register_module("out", nn::Linear(hidden, 1))) {}
  torch::Tensor forward(const PolicyInput& s, const torch::Tensor& a) override {
    return out_(torch::relu(fc2_(torch::relu(fc1_(torch::cat({s.goal, a}, 1))))));
  }

 private:
  nn::Linear fc1_, fc2_, out_;
};

// The seed's bug: a critic whose output broadcasts to [B, B, 1].
class BroadcastBugCritic : public MlpCritic {
 public:
  BroadcastBugCritic() : MlpCritic(4) {}
  torch::Tensor forward(const PolicyInput& s, const torch::Tensor& a) override {
    const torch::Tensor q = MlpCritic::forward(s, a);
    return q.unsqueeze(0).expand({q.size(0), q.size(0), 1});
  }
};

ActorFactory Actors(int64_t hidden) {
  return [hidden] { return std::make_shared<MlpActor>(hidden); };
}
CriticFactory Critics(int64_t hidden) {
  return [hidden] { return std::make_shared<MlpCritic>(hidden); };
}

PolicyInput Positions(const torch::Tensor& pos) {
  const int64_t b = pos.size(0);
  return {torch::zeros({b, 1}), torch::zeros({b, 2}), pos};
}

Td3Batch RandomBatch(int64_t b) {
  return {Positions(torch::rand({b, 2})), torch::rand({b, 2}) * 2 - 1, torch::rand({b, 1}),
          torch::zeros({b, 1}), Positions(torch::rand({b, 2}))};
}

std::vector<torch::Tensor> Snapshot(const Td3& td3) {
  std::vector<torch::Tensor> out;
  const std::vector<const nn::Module*> modules = {
      td3.actor().get(),   td3.target_actor().get(),   td3.critic(0).get(),
      td3.critic(1).get(), td3.target_critic(0).get(), td3.target_critic(1).get()};
  for (const nn::Module* m : modules) {
    for (const auto& p : m->parameters()) out.push_back(p.detach().clone());
  }
  return out;
}

bool Same(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!torch::equal(a[i], b[i])) return false;
  }
  return a.size() == b.size();
}

// Zero weights; output bias `q`: the critic answers q for every state and action.
void MakeConstant(common::nn::CriticNet& critic, float q) {
  torch::NoGradGuard no_grad;
  for (auto& p : critic.parameters()) p.zero_();
  critic.named_parameters()["out.bias"].fill_(q);
}

// --- point-mass goal task --------------------------------------------------------------------
// Position x in the plane, goal at the origin, action = velocity (|a_i| <= 1, dt 0.1).
// Reward = 10 x progress toward the goal; terminal on arrival (|x| < 0.1); truncated after
// kHorizon steps. Starts on the unit circle, so the best return is ~9 and a random policy's ~0.
constexpr int kHorizon = 20;
constexpr double kArrival = 0.1;

struct PointMass {
  torch::Tensor pos;  // [N, 2]
};

// One step of N point masses: next positions, rewards [N, 1], terminal [N, 1].
void Step(const torch::Tensor& pos, const torch::Tensor& action, torch::Tensor* next,
          torch::Tensor* reward, torch::Tensor* terminal) {
  *next = pos + 0.1 * action;
  const torch::Tensor d0 = pos.norm(2, 1, true), d1 = next->norm(2, 1, true);
  *reward = 10.0 * (d0 - d1);
  *terminal = (d1 < kArrival).to(torch::kFloat);
}

torch::Tensor CircleStarts(int n) {
  const torch::Tensor angle = torch::arange(n, torch::kFloat) * (2.0 * M_PI / n) + 0.3;
  return torch::stack({angle.cos(), angle.sin()}, 1);
}

// Mean undiscounted return of `policy` from CircleStarts(16).
template <typename Policy>
double EvalReturn(Policy policy) {
  torch::NoGradGuard no_grad;
  torch::Tensor pos = CircleStarts(16);
  torch::Tensor alive = torch::ones({16, 1});
  torch::Tensor total = torch::zeros({16, 1});
  for (int t = 0; t < kHorizon; ++t) {
    torch::Tensor next, reward, terminal;
    Step(pos, policy(pos), &next, &reward, &terminal);
    total += alive * reward;
    alive = alive * (1 - terminal);
    pos = next;
  }
  return total.mean().item<double>();
}

TEST(Td3Test, LearnsThePointMassGoalTask) {
  torch::set_num_threads(1);
  torch::manual_seed(7);
  config::Td3Config cfg;
  cfg.set_gamma(0.9);
  cfg.set_tau(0.01);
  cfg.set_actor_lr(1e-3);
  cfg.set_critic_lr(1e-3);
  cfg.set_exploration_decay_steps(3000);
  cfg.set_exploration_noise_start(0.5);
  cfg.set_exploration_noise_end(0.1);
  Td3 td3(cfg, Actors(32), Critics(32), torch::kCPU);

  constexpr double kThreshold = 6.0;
  const double random_return =
      EvalReturn([](const torch::Tensor& p) { return torch::rand_like(p) * 2 - 1; });
  std::printf("random policy return %.2f (threshold %.1f, best ~9)\n", random_return, kThreshold);
  ASSERT_LT(random_return, kThreshold);
  const auto actor_policy = [&](const torch::Tensor& p) {
    return td3.actor()->forward(Positions(p));
  };
  const double untrained_return = EvalReturn(actor_policy);
  std::printf("untrained actor return %.2f\n", untrained_return);
  ASSERT_LT(untrained_return, kThreshold);

  constexpr int kCapacity = 20000, kWarmup = 256, kMaxSteps = 6000, kBatch = 64;
  torch::Tensor s = torch::zeros({kCapacity, 2}), a = torch::zeros({kCapacity, 2});
  torch::Tensor r = torch::zeros({kCapacity, 1}), d = torch::zeros({kCapacity, 1});
  torch::Tensor s2 = torch::zeros({kCapacity, 2});
  torch::Tensor pos = CircleStarts(1) * (torch::rand({1, 1}) + 0.5);
  int t_in_episode = 0;
  double learned = -1e9;
  int steps = 0;
  for (; steps < kMaxSteps; ++steps) {
    torch::Tensor action;
    if (steps < kWarmup) {
      action = torch::rand({1, 2}) * 2 - 1;
    } else {
      torch::NoGradGuard no_grad;
      const double std = common::ExplorationNoiseStd(cfg, steps);
      action = (td3.actor()->forward(Positions(pos)) + std * torch::randn({1, 2})).clamp(-1, 1);
    }
    torch::Tensor next, reward, terminal;
    Step(pos, action, &next, &reward, &terminal);
    const int i = steps % kCapacity;
    s[i] = pos[0];
    a[i] = action[0];
    r[i] = reward[0];
    d[i] = terminal[0];
    s2[i] = next[0];
    ++t_in_episode;
    const bool truncated = t_in_episode >= kHorizon;
    if (terminal.item<float>() > 0 || truncated) {
      const torch::Tensor angle = torch::rand({1}) * 2 * M_PI;
      pos = torch::stack({angle.cos(), angle.sin()}, 1) * (torch::rand({1, 1}) + 0.5);
      t_in_episode = 0;
    } else {
      pos = next;
    }
    if (steps < kWarmup) continue;
    const torch::Tensor idx = torch::randint(std::min(steps + 1, kCapacity), {kBatch});
    const auto stats = td3.Update({Positions(s.index_select(0, idx)), a.index_select(0, idx),
                                   r.index_select(0, idx), d.index_select(0, idx),
                                   Positions(s2.index_select(0, idx))});
    ASSERT_FALSE(stats.skipped);
    if (steps % 250 == 0) {
      learned = EvalReturn(actor_policy);
      std::printf("step %d: return %.2f, critic loss %.4f, mean Q %.4f, mean reward %.4f\n", steps,
                  learned, stats.critic_loss, stats.mean_q,
                  r.index_select(0, idx).mean().item<float>());
      if (learned >= kThreshold) break;
    }
  }
  EXPECT_GE(learned, kThreshold) << "after " << steps << " steps";
}

TEST(Td3Test, CriticsRegressOntoTerminalRewards) {
  torch::manual_seed(6);
  config::Td3Config cfg;
  cfg.set_critic_lr(1e-2);
  Td3 td3(cfg, Actors(8), Critics(8), torch::kCPU);
  Td3Batch batch = RandomBatch(16);
  batch.reward = torch::full({16, 1}, 1.5f);
  batch.done = torch::ones({16, 1});
  Td3UpdateStats stats;
  for (int i = 0; i < 300; ++i) stats = td3.Update(batch);
  EXPECT_NEAR(stats.mean_q, 1.5, 0.05);
  EXPECT_LT(stats.critic_loss, 0.01);
}

// Real rows (the first 12) pay 1.5, imagined ones (the last 4) pay -2, at distinct states: each
// kind's fit reports its own Q and TD error; a batch without imagined rows has no imagined fit.
TEST(Td3Test, RealAndImaginedRowsAreFittedApart) {
  torch::manual_seed(7);
  config::Td3Config cfg;
  cfg.set_critic_lr(1e-2);
  Td3 td3(cfg, Actors(8), Critics(8), torch::kCPU);
  Td3Batch batch = RandomBatch(16);
  batch.state.goal.slice(0, 12, 16).add_(3.0f);
  batch.reward = torch::full({16, 1}, 1.5f);
  batch.reward.slice(0, 12, 16).fill_(-2.0f);
  batch.done = torch::ones({16, 1});
  batch.imagined_rows = 4;
  Td3UpdateStats stats;
  for (int i = 0; i < 500; ++i) stats = td3.Update(batch);
  ASSERT_TRUE(stats.real.has_value());
  ASSERT_TRUE(stats.imagined.has_value());
  EXPECT_NEAR(stats.real->mean_q, 1.5, 0.1);
  EXPECT_NEAR(stats.imagined->mean_q, -2.0, 0.1);
  EXPECT_LT(stats.real->mean_abs_td_error, 0.2);
  EXPECT_LT(stats.imagined->mean_abs_td_error, 0.2);
  batch.imagined_rows = 0;
  EXPECT_FALSE(td3.Update(batch).imagined.has_value());
  batch.imagined_rows = 17;
  EXPECT_THROW(td3.Update(batch), std::invalid_argument);
}

TEST(Td3Test, TargetsAreBx1AndBroadcastShapesAreCaught) {
  torch::manual_seed(1);
  config::Td3Config cfg;
  Td3 td3(cfg, Actors(8), Critics(8), torch::kCPU);
  const Td3Batch batch = RandomBatch(5);
  EXPECT_EQ(td3.Target(batch).sizes(), torch::IntArrayRef({5, 1}));

  Td3Batch flat_reward = batch;
  flat_reward.reward = batch.reward.view({5});
  EXPECT_THROW(td3.Target(flat_reward), std::invalid_argument);
  Td3Batch bb_reward = batch;
  bb_reward.reward = batch.reward.unsqueeze(0).expand({5, 5, 1});
  EXPECT_THROW(td3.Update(bb_reward), std::invalid_argument);
  Td3Batch flat_done = batch;
  flat_done.done = batch.done.view({5});
  EXPECT_THROW(td3.Update(flat_done), std::invalid_argument);

  Td3 buggy(
      cfg, Actors(8), [] { return std::make_shared<BroadcastBugCritic>(); }, torch::kCPU);
  EXPECT_THROW(buggy.Target(batch), std::invalid_argument);
  EXPECT_THROW(buggy.Update(batch), std::invalid_argument);
}

TEST(Td3Test, TerminalDoesNotBootstrapTruncatedDoes) {
  config::Td3Config cfg;  // gamma 0.99
  Td3 td3(cfg, Actors(8), Critics(8), torch::kCPU);
  MakeConstant(*td3.target_critic(0), 2.0f);
  MakeConstant(*td3.target_critic(1), 3.0f);  // the min picks critic 1's 2.0
  Td3Batch batch = RandomBatch(2);
  batch.reward = torch::tensor({{1.0f}, {-4.0f}});
  batch.done = torch::tensor({{0.0f}, {1.0f}});  // row 0 truncated or mid-episode, row 1 terminal
  const torch::Tensor target = td3.Target(batch);
  EXPECT_NEAR(target[0][0].item<float>(), 1.0 + 0.99 * 2.0, 1e-5);
  EXPECT_NEAR(target[1][0].item<float>(), -4.0, 1e-6);
}

TEST(Td3Test, NonFiniteBatchIsSkippedCountedAndNotApplied) {
  torch::manual_seed(2);
  config::Td3Config cfg;
  cfg.set_policy_delay(1);
  Td3 td3(cfg, Actors(8), Critics(8), torch::kCPU);
  Td3Batch batch = RandomBatch(4);
  batch.reward[2][0] = std::numeric_limits<float>::quiet_NaN();
  const auto before = Snapshot(td3);
  const Td3UpdateStats stats = td3.Update(batch);
  EXPECT_TRUE(stats.skipped);
  EXPECT_EQ(stats.skipped_total, 1u);
  EXPECT_EQ(stats.updates_total, 0u);
  EXPECT_FALSE(stats.actor_loss.has_value());
  EXPECT_TRUE(Same(before, Snapshot(td3)));

  const Td3UpdateStats ok = td3.Update(RandomBatch(4));
  EXPECT_FALSE(ok.skipped);
  EXPECT_EQ(ok.skipped_total, 1u);
  EXPECT_EQ(ok.updates_total, 1u);
  EXPECT_FALSE(Same(before, Snapshot(td3)));
}

TEST(Td3Test, ActorAndTargetsWaitForThePolicyDelay) {
  torch::manual_seed(3);
  config::Td3Config cfg;  // policy_delay 2
  Td3 td3(cfg, Actors(8), Critics(8), torch::kCPU);
  const auto target_before = td3.target_critic(0)->parameters()[0].clone();
  const auto actor_before = td3.actor()->parameters()[0].clone();
  const auto first = td3.Update(RandomBatch(4));
  EXPECT_FALSE(first.actor_loss.has_value());
  EXPECT_TRUE(torch::equal(target_before, td3.target_critic(0)->parameters()[0]));
  EXPECT_TRUE(torch::equal(actor_before, td3.actor()->parameters()[0]));
  const auto second = td3.Update(RandomBatch(4));
  EXPECT_TRUE(second.actor_loss.has_value());
  EXPECT_FALSE(torch::equal(target_before, td3.target_critic(0)->parameters()[0]));
  EXPECT_FALSE(torch::equal(actor_before, td3.actor()->parameters()[0]));
}

TEST(Td3Test, TargetsStartAsCopies) {
  torch::manual_seed(4);
  Td3 td3(config::Td3Config(), Actors(8), Critics(8), torch::kCPU);
  const Td3Batch batch = RandomBatch(3);
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(
      torch::equal(td3.actor()->forward(batch.state), td3.target_actor()->forward(batch.state)));
  EXPECT_TRUE(torch::equal(td3.critic(1)->forward(batch.state, batch.action),
                           td3.target_critic(1)->forward(batch.state, batch.action)));
}

TEST(Td3Test, HardUpdateCopies) {
  nn::Linear target(2, 1), source(2, 1);
  HardUpdate(*target, *source);
  EXPECT_TRUE(torch::equal(target->weight, source->weight));
  EXPECT_TRUE(torch::equal(target->bias, source->bias));
  nn::Linear other(3, 1);
  EXPECT_THROW(HardUpdate(*other, *source), std::invalid_argument);
}

// A critic indifferent to the action gives the actor no gradient but the penalty's: without it an
// actor saturated at u = 8 stays there, with it the actor comes back off tanh's tails.
TEST(Td3Test, APreactivationPenaltyPullsASaturatedActorOffTanhsTails) {
  for (const double penalty : {0.0, 1.0}) {
    SCOPED_TRACE(penalty);
    config::Td3Config cfg;
    cfg.set_critic_lr(0.0);
    cfg.set_actor_lr(0.05);
    cfg.set_policy_delay(1);
    cfg.set_actor_preactivation_penalty(penalty);
    torch::manual_seed(3);
    Td3 td3(cfg, Actors(8), Critics(8), torch::kCPU);
    MakeConstant(*td3.critic(0), 0.0f);
    MakeConstant(*td3.critic(1), 0.0f);
    {
      torch::NoGradGuard no_grad;
      auto params = td3.actor()->named_parameters();
      params["out.weight"].zero_();
      params["out.bias"].fill_(8.0f);
    }
    std::vector<double> saturation;
    for (int i = 0; i < 300; ++i) {
      const Td3UpdateStats stats = td3.Update(RandomBatch(16));
      ASSERT_TRUE(stats.actor_saturation.has_value()) << i;
      saturation.push_back(*stats.actor_saturation);
    }
    EXPECT_EQ(saturation.front(), 1.0);
    EXPECT_EQ(saturation.back(), penalty > 0.0 ? 0.0 : 1.0);
  }
}

TEST(Td3Test, SaturatedFractionCountsEntriesPastThree) {
  EXPECT_DOUBLE_EQ(SaturatedFraction(torch::tensor({-4.0f, -2.9f, 0.0f, 3.1f})), 0.5);
}

TEST(Td3Test, ExplorationNoiseDecaysLinearly) {
  config::Td3Config cfg;
  cfg.set_exploration_noise_start(0.5);
  cfg.set_exploration_noise_end(0.1);
  cfg.set_exploration_decay_steps(100);
  EXPECT_DOUBLE_EQ(common::ExplorationNoiseStd(cfg, 0), 0.5);
  EXPECT_NEAR(common::ExplorationNoiseStd(cfg, 50), 0.3, 1e-12);
  EXPECT_NEAR(common::ExplorationNoiseStd(cfg, 100), 0.1, 1e-12);
  EXPECT_NEAR(common::ExplorationNoiseStd(cfg, 100000), 0.1, 1e-12);
}

TEST(Td3Test, UpdatesThePaperNetworks) {
  torch::manual_seed(5);
  config::Config cfg;
  cfg.mutable_encoder()->set_kind(config::RAW_SCANS);
  cfg.mutable_laser()->set_beams(32);
  Td3 td3(
      cfg.td3(), [&] { return std::make_shared<common::nn::PolicyActor>(cfg); },
      [&] { return std::make_shared<common::nn::PolicyCritic>(cfg); }, torch::kCPU);
  auto state = [] {
    return PolicyInput{torch::rand({4, 3, 32}), torch::rand({4, 2}), torch::rand({4, 2})};
  };
  const Td3Batch batch{state(), torch::rand({4, 2}) * 2 - 1, torch::rand({4, 1}),
                       torch::zeros({4, 1}), state()};
  td3.Update(batch);
  const auto stats = td3.Update(batch);
  EXPECT_FALSE(stats.skipped);
  EXPECT_TRUE(stats.actor_loss.has_value());
  EXPECT_TRUE(std::isfinite(stats.critic_loss));
}

// The paper's critic evaluated one twin at a time (CriticNet's default ForwardTwin).
class SeparateTwinCritic : public common::nn::PolicyCritic {
 public:
  using PolicyCritic::PolicyCritic;
  std::array<torch::Tensor, 2> ForwardTwin(common::nn::CriticNet& other, const PolicyInput& state,
                                           const torch::Tensor& action) override {
    return CriticNet::ForwardTwin(other, state, action);
  }
};

// The gradients the last Update applied to every parameter of `net` (clipped).
std::vector<torch::Tensor> AppliedGrads(const nn::Module& net) {
  std::vector<torch::Tensor> out;
  for (const auto& p : net.parameters()) out.push_back(p.grad().clone());
  return out;
}

void ExpectClose(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b,
                 const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(torch::allclose(a[i], b[i], 1e-4, 1e-6))
        << what << " " << i << ": max diff " << (a[i] - b[i]).abs().max().item<float>();
  }
}

// Same seeds, same batch: the fused twin critics give the losses and gradients of separate ones
// (Adam's steps amplify rounding in near-zero gradients, so parameters are not compared).
TEST(Td3Test, FusedTwinCriticsUpdateLikeSeparateOnes) {
  config::Config cfg;
  cfg.mutable_map()->set_frames(4);
  cfg.mutable_map()->set_rows(16);
  cfg.mutable_map()->set_cols(32);
  const auto actors = [&] { return std::make_shared<common::nn::PolicyActor>(cfg); };
  torch::manual_seed(8);
  Td3 fused(
      cfg.td3(), actors, [&] { return std::make_shared<common::nn::PolicyCritic>(cfg); },
      torch::kCPU);
  torch::manual_seed(8);
  Td3 separate(
      cfg.td3(), actors, [&] { return std::make_shared<SeparateTwinCritic>(cfg); }, torch::kCPU);
  auto state = [] {
    return PolicyInput{(torch::rand({4, 4, 16, 32}) < 0.1).to(torch::kFloat), torch::rand({4, 2}),
                       torch::rand({4, 2})};
  };
  const Td3Batch batch{state(), torch::rand({4, 2}) * 2 - 1, torch::rand({4, 1}),
                       torch::zeros({4, 1}), state()};
  for (int i = 0; i < 2; ++i) {  // the second update also updates the actor (policy_delay 2)
    torch::manual_seed(9 + i);
    const auto a = fused.Update(batch);
    torch::manual_seed(9 + i);
    const auto b = separate.Update(batch);
    EXPECT_NEAR(a.critic_loss, b.critic_loss, 1e-5 * (1.0 + std::abs(b.critic_loss)));
    for (int c = 0; c < 2; ++c) {
      ExpectClose(AppliedGrads(*fused.critic(c)), AppliedGrads(*separate.critic(c)), "critic");
    }
    ASSERT_EQ(a.actor_loss.has_value(), i == 1);
    ASSERT_EQ(b.actor_loss.has_value(), i == 1);
  }
  ExpectClose(AppliedGrads(*fused.actor()), AppliedGrads(*separate.actor()), "actor");
}

}  // namespace
}  // namespace socnav::learner
