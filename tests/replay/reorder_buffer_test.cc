// replay::ReorderBuffer: batches ahead of a gap are held and handed back in sequence order,
// malformed sequences do not block, and the bounds (per actor, over all) drop the highest
// sequence.

#include "replay/reorder_buffer.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "tests/replay/test_records.h"

namespace socnav::replay {
namespace {

using testing_records::MakeEpisode;

std::vector<common::StepRecord> Batch(uint64_t sequence) { return MakeEpisode(1, sequence, 2, 4); }

// Hands out everything contiguous after `watermark` as a store would, returning the sequences.
std::vector<uint64_t> Drain(ReorderBuffer& buffer, uint32_t actor, uint64_t* watermark) {
  std::vector<uint64_t> out;
  while (auto held = buffer.TakeNext(actor, *watermark)) {
    EXPECT_EQ(held->records.front().episode, held->sequence);
    out.push_back(held->sequence);
    *watermark = held->sequence;
  }
  return out;
}

TEST(ReorderBuffer, NewestFirstIsReleasedOnceTheGapFills) {
  ReorderBuffer buffer;
  uint64_t watermark = 0;
  EXPECT_EQ(buffer.NextExpected(1, watermark), 1u);
  buffer.Hold(1, 4, Batch(4));
  EXPECT_TRUE(Drain(buffer, 1, &watermark).empty());
  for (uint64_t s = 1; s <= 3; ++s) {
    ASSERT_EQ(buffer.NextExpected(1, watermark), s);
    watermark = s;  // stored directly
  }
  EXPECT_EQ(Drain(buffer, 1, &watermark), (std::vector<uint64_t>{4}));
  const ReorderCounters c = buffer.counters();
  EXPECT_EQ(c.held, 0u);
  EXPECT_EQ(c.held_ever, 1u);
  EXPECT_EQ(c.released, 1u);
}

TEST(ReorderBuffer, ActorsAreIndependentAndStaleEntriesAreForgotten) {
  ReorderBuffer buffer;
  buffer.Hold(1, 3, Batch(3));
  buffer.Hold(2, 2, MakeEpisode(2, 2, 2, 4));
  buffer.Hold(1, 3, Batch(99));  // a second copy of 3: the first one stays
  EXPECT_EQ(buffer.counters().held, 2u);
  uint64_t watermark = 5;  // actor 1 got past 3 another way
  EXPECT_TRUE(Drain(buffer, 1, &watermark).empty());
  EXPECT_EQ(buffer.counters().held, 1u);
  uint64_t other = 1;
  EXPECT_EQ(Drain(buffer, 2, &other), (std::vector<uint64_t>{2}));
}

TEST(ReorderBuffer, SkippedSequencesDoNotBlockLaterOnes) {
  ReorderBuffer buffer;
  buffer.Hold(1, 3, Batch(3));
  buffer.Skip(1, 2);
  uint64_t watermark = 0;
  EXPECT_EQ(buffer.NextExpected(1, watermark), 1u);
  watermark = 1;
  EXPECT_EQ(buffer.NextExpected(1, watermark), 3u);
  EXPECT_EQ(Drain(buffer, 1, &watermark), (std::vector<uint64_t>{3}));
  EXPECT_EQ(buffer.counters().held, 0u);
}

TEST(ReorderBuffer, PastTheBoundTheHighestSequenceIsDropped) {
  ReorderBuffer buffer(3);
  for (uint64_t s : {5, 3, 4, 6}) buffer.Hold(1, s, Batch(s));
  EXPECT_EQ(buffer.counters().held, 3u);
  EXPECT_EQ(buffer.counters().overflow, 1u);
  uint64_t watermark = 2;
  EXPECT_EQ(Drain(buffer, 1, &watermark), (std::vector<uint64_t>{3, 4, 5}));
  EXPECT_THROW(ReorderBuffer(0), std::invalid_argument);
}

TEST(ReorderBuffer, ManyActorIdsStayWithinTheTotalBound) {
  ReorderBuffer buffer(4, 6);
  for (uint64_t s : {5, 6, 7}) buffer.Hold(1, s, Batch(s));
  for (uint64_t s : {5, 6, 7}) buffer.Hold(2, s, Batch(s));
  EXPECT_EQ(buffer.counters().held, 6u);
  // A seventh entry drops the highest of the actor holding the most (actor 1, the first found).
  buffer.Hold(3, 9, Batch(9));
  EXPECT_EQ(buffer.counters().held, 6u);
  EXPECT_EQ(buffer.counters().overflow, 1u);
  uint64_t watermark = 4;
  EXPECT_EQ(Drain(buffer, 1, &watermark), (std::vector<uint64_t>{5, 6}));
  // A sender inventing actor ids cannot grow it: each new one pushes an older entry out.
  for (uint32_t actor = 100; actor < 1100; ++actor) buffer.Hold(actor, 3, Batch(3));
  EXPECT_EQ(buffer.counters().held, 6u);
  EXPECT_EQ(buffer.counters().overflow, 1u + 1000u - 2u) << "2 entries freed by the drain above";
  EXPECT_THROW(ReorderBuffer(4, 0), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::replay
