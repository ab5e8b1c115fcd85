// replay::ValidateSampleBatch: a reply a client can use passes, and each way a broken or hostile
// replay could hand it something else is named by kind and item.
#include "replay/sample_batch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace socnav::replay {
namespace {

const SampleLimits kLimits{8, 3, StackShape{3, 4, 6}};

TransitionSample GoodTransition() {
  TransitionSample s;
  s.step = 5;
  s.frames.resize(4);
  for (SampleFrame& f : s.frames) f.scan_mm.assign(8, 1500);
  s.action = {0.5f, -1.0f};
  s.reward = -0.25f;
  return s;
}

ImaginedItem GoodImagined() {
  ImaginedTransitionData d;
  d.stack.assign(kLimits.shape.voxels(), 1);
  d.next_stack.assign(kLimits.shape.voxels(), 0);
  return {EncodeImagined(kLimits.shape, d), 3, 4};
}

// The kind ValidateSampleBatch gives `batch` ("" when it passes).
std::string KindOf(const SampleBatch& batch) {
  const std::optional<std::string> reason = ValidateSampleBatch(batch, kLimits);
  return reason ? reason->substr(0, reason->find(':')) : "";
}

TEST(ValidateSampleBatch, UsableRepliesPass) {
  SampleBatch batch;
  batch.transitions = {GoodTransition(), GoodTransition()};
  batch.transitions[1].frames.resize(2);  // the first transition of an episode: records 0 and 1
  batch.imagined = {GoodImagined()};
  EXPECT_EQ(KindOf(batch), "");
  EXPECT_EQ(KindOf(SampleBatch{}), "") << "an empty reply (an error reply) has nothing wrong";
}

TEST(ValidateSampleBatch, EachBrokenFieldIsNamedWithItsItem) {
  const auto with = [](auto change) {
    SampleBatch batch;
    batch.transitions = {GoodTransition(), GoodTransition()};
    change(batch.transitions[1]);
    return batch;
  };
  EXPECT_EQ(KindOf(with([](TransitionSample& s) { s.frames.clear(); })), "frames");
  // Found by Fuzz.sample_reply: one record is no transition, and the learner's RebuildStacks
  // threw on it where the client had promised a usable batch.
  EXPECT_EQ(KindOf(with([](TransitionSample& s) { s.frames.resize(1); })), "frames");
  EXPECT_EQ(KindOf(with([](TransitionSample& s) { s.frames.resize(5, s.frames[0]); })), "frames");
  EXPECT_EQ(KindOf(with([](TransitionSample& s) { s.frames[2].scan_mm.pop_back(); })),
            "scan_length");
  EXPECT_EQ(KindOf(with([](TransitionSample& s) { s.frames[0].pose[2] = NAN; })), "non_finite");
  EXPECT_EQ(
      KindOf(with([](TransitionSample& s) { s.reward = std::numeric_limits<float>::infinity(); })),
      "non_finite");
  EXPECT_EQ(KindOf(with([](TransitionSample& s) { s.next_goal[0] = NAN; })), "non_finite");
  EXPECT_EQ(KindOf(with([](TransitionSample& s) { s.action[1] = 1.5f; })), "action_range");
  const std::optional<std::string> reason =
      ValidateSampleBatch(with([](TransitionSample& s) { s.frames[2].scan_mm.clear(); }), kLimits);
  ASSERT_TRUE(reason);
  EXPECT_NE(reason->find("item 1 frame 2 has 0 ranges, expected 8 beams"), std::string::npos)
      << *reason;

  SampleBatch imagined;
  imagined.imagined = {GoodImagined(), GoodImagined()};
  imagined.imagined[1].data.pop_back();
  const std::optional<std::string> bad = ValidateSampleBatch(imagined, kLimits);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->rfind("imagined: item 1: ", 0), 0u) << *bad;
}

}  // namespace
}  // namespace socnav::replay
