// MixedSampler over a scripted reply source: the real/imagined split, real only while the model
// table has nothing (or waiting for it under STRICT), leftovers kept for the next batch, bad
// imagined items dropped, stop honoured.
#include "learner/mixed_sampler.h"

#include <gtest/gtest.h>

#include <deque>
#include <map>

#include "tests/learner/learner_test_util.h"

namespace socnav::learner {
namespace {

using testing::MakeImagined;
using testing::MakeSample;
using testing::TinyConfig;

// Replies queued per table; a table with none answers nullopt (a timeout).
struct ScriptedSource {
  std::map<std::string, std::deque<replay::SampleBatch>> replies;
  std::map<std::string, int> calls;

  ReplySource Source() {
    return [this](const std::string& table, std::chrono::nanoseconds) {
      ++calls[table];
      std::deque<replay::SampleBatch>& q = replies[table];
      if (q.empty()) return std::optional<replay::SampleBatch>();
      replay::SampleBatch b = std::move(q.front());
      q.pop_front();
      return std::optional<replay::SampleBatch>(std::move(b));
    };
  }
};

replay::SampleBatch EnvReply(const config::Config& cfg, uint32_t n, uint64_t inserts) {
  replay::SampleBatch b;
  b.table = "env";
  b.env_inserts = inserts;
  for (uint32_t i = 0; i < n; ++i) b.transitions.push_back(MakeSample(cfg, 1 + i, false, false));
  return b;
}

replay::SampleBatch ModelReply(const config::Config& cfg, uint32_t n) {
  const replay::StackShape shape{cfg.map().frames(), cfg.map().rows(), cfg.map().cols()};
  replay::SampleBatch b;
  b.table = "model";
  for (uint32_t i = 0; i < n; ++i) {
    b.imagined.push_back({replay::EncodeImagined(shape, MakeImagined(cfg, 3 + i, false)), 1, 1});
  }
  return b;
}

MixedSamplerOptions Fast() {
  MixedSamplerOptions o;
  o.model_timeout = std::chrono::milliseconds(1);
  o.env_poll = std::chrono::milliseconds(1);
  return o;
}

TEST(MixedSampler, MixesByRealRatioAndKeepsLeftovers) {
  config::Config cfg = TinyConfig();
  cfg.mutable_td3()->set_batch_size(8);
  cfg.mutable_mbpo()->set_real_ratio(0.25);
  ScriptedSource src;
  MixedSampler sampler(cfg, src.Source(), Fast());
  EXPECT_EQ(sampler.env_request_size(), 2u);
  EXPECT_EQ(sampler.model_request_size(), 6u);
  src.replies["env"] = {EnvReply(cfg, 3, 10), EnvReply(cfg, 2, 12)};
  src.replies["model"] = {ModelReply(cfg, 6), ModelReply(cfg, 6)};

  const std::optional<MixedDraw> first = sampler.Draw([] { return false; });
  ASSERT_TRUE(first);
  EXPECT_EQ(first->real.size(), 2u);
  EXPECT_EQ(first->imagined.size(), 6u);
  EXPECT_EQ(first->env_inserts, 10u);
  EXPECT_EQ(first->imagined[0].stack, MakeImagined(cfg, 3, false).stack);

  // One real item was left over from the reply of 3: the next batch needs one more reply only.
  const std::optional<MixedDraw> second = sampler.Draw([] { return false; });
  ASSERT_TRUE(second);
  EXPECT_EQ(second->real.size(), 2u);
  EXPECT_EQ(second->real[0].step, 3u);
  EXPECT_EQ(second->env_inserts, 12u);
  EXPECT_EQ(src.calls["env"], 2);
  EXPECT_EQ(sampler.counters().real_used, 4u);
  EXPECT_EQ(sampler.counters().imagined_used, 12u);
  EXPECT_EQ(sampler.counters().model_unavailable, 0u);
}

TEST(MixedSampler, UsesRealOnlyWhileTheModelTableHasNothing) {
  config::Config cfg = TinyConfig();
  cfg.mutable_td3()->set_batch_size(4);
  cfg.mutable_mbpo()->set_real_ratio(0.25);
  ScriptedSource src;
  replay::SampleBatch not_ready;
  not_ready.table = "model";
  not_ready.error = "table \"model\" has 0 items, fewer than its minimum 1";
  src.replies["model"] = {not_ready};
  src.replies["env"] = {EnvReply(cfg, 1, 5), EnvReply(cfg, 1, 5), EnvReply(cfg, 1, 5),
                        EnvReply(cfg, 1, 5), EnvReply(cfg, 1, 5), EnvReply(cfg, 1, 5),
                        EnvReply(cfg, 1, 5), EnvReply(cfg, 1, 5)};
  MixedSampler sampler(cfg, src.Source(), Fast());
  std::optional<MixedDraw> draw = sampler.Draw([] { return false; });
  ASSERT_TRUE(draw);
  EXPECT_EQ(draw->real.size(), 4u);
  EXPECT_TRUE(draw->imagined.empty());
  draw = sampler.Draw([] { return false; });  // no model reply in time: real only as well
  ASSERT_TRUE(draw);
  EXPECT_EQ(draw->real.size(), 4u);
  EXPECT_EQ(sampler.counters().model_unavailable, 2u);
}

TEST(MixedSampler, WaitsForTheModelInsteadOfFallingBackWhenTold) {
  config::Config cfg = TinyConfig();
  cfg.mutable_td3()->set_batch_size(4);
  cfg.mutable_mbpo()->set_real_ratio(0.25);
  ScriptedSource src;
  replay::SampleBatch not_ready;
  not_ready.table = "model";
  not_ready.error = "rate limiter timeout";
  // Two refusals and a timeout (no reply) before the first imagined items come.
  src.replies["model"] = {not_ready, not_ready};
  src.replies["env"] = {EnvReply(cfg, 1, 5)};
  MixedSamplerOptions options = Fast();
  options.wait_for_model = true;
  MixedSampler sampler(cfg, src.Source(), options);
  int polls = 0;
  const std::optional<MixedDraw> draw = sampler.Draw([&] {
    if (++polls == 3) src.replies["model"].push_back(ModelReply(cfg, 3));
    return polls > 50;
  });
  ASSERT_TRUE(draw);
  EXPECT_EQ(draw->real.size(), 1u);
  EXPECT_EQ(draw->imagined.size(), 3u);
  EXPECT_EQ(sampler.counters().model_unavailable, 0u);
  EXPECT_EQ(sampler.counters().model_waits, 3u);
  // And it stops while waiting.
  EXPECT_FALSE(sampler.Draw([] { return true; }));
}

TEST(MixedSampler, DropsItemsThatDoNotDecode) {
  config::Config cfg = TinyConfig();
  cfg.mutable_td3()->set_batch_size(4);
  cfg.mutable_mbpo()->set_real_ratio(0.5);
  ScriptedSource src;
  replay::SampleBatch model = ModelReply(cfg, 2);
  model.imagined[1].data.resize(10);
  src.replies["model"] = {model, ModelReply(cfg, 2)};
  src.replies["env"] = {EnvReply(cfg, 2, 1)};
  MixedSampler sampler(cfg, src.Source(), Fast());
  const std::optional<MixedDraw> draw = sampler.Draw([] { return false; });
  ASSERT_TRUE(draw);
  EXPECT_EQ(draw->imagined.size(), 2u);
  EXPECT_EQ(sampler.counters().imagined_dropped, 1u);
}

TEST(MixedSampler, StopsWhileWaitingForRealItems) {
  config::Config cfg = TinyConfig();
  cfg.mutable_mbpo()->set_real_ratio(1.0);
  ScriptedSource src;
  replay::SampleBatch err;
  err.table = "env";
  err.error = "below min size";
  src.replies["env"] = {err};
  MixedSampler sampler(cfg, src.Source(), Fast());
  EXPECT_EQ(sampler.model_request_size(), 0u);
  int polls = 0;
  EXPECT_FALSE(sampler.Draw([&polls] { return ++polls > 5; }));
  EXPECT_EQ(sampler.counters().env_errors, 1u);
  EXPECT_EQ(src.calls["model"], 0);
}

}  // namespace
}  // namespace socnav::learner
