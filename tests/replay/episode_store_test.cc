#include "replay/episode_store.h"

#include <gtest/gtest.h>

#include <optional>
#include <stdexcept>

#include "test_records.h"

namespace socnav::replay {
namespace {

using testing_records::MakeRecord;

constexpr uint32_t kBeams = 8;

TEST(ReplayEpisodeStore, StoresContiguousStepsOnce) {
  EpisodeStore store(kBeams);
  for (uint32_t k = 0; k < 5; ++k) {
    EXPECT_EQ(store.Append(MakeRecord(1, 7, k, kBeams), 0).status, AppendStatus::kStored);
  }
  const Episode* e = store.Find({1, 1, 0, 7});
  ASSERT_NE(e, nullptr);
  ASSERT_EQ(e->size(), 5u);
  const common::StepRecord want = MakeRecord(1, 7, 3, kBeams);
  EXPECT_TRUE(std::equal(want.scan_mm.begin(), want.scan_mm.end(), e->step(3).scan_mm));
  EXPECT_EQ(e->step(3).pose, want.pose);
  EXPECT_EQ(e->step(3).policy_version, want.policy_version);
  EXPECT_EQ(store.counters().records, 5u);
  EXPECT_EQ(store.counters().episodes, 1u);
}

TEST(ReplayEpisodeStore, DuplicatesAreDroppedAndCounted) {
  EpisodeStore store(kBeams);
  store.Append(MakeRecord(1, 7, 0, kBeams), 0);
  store.Append(MakeRecord(1, 7, 1, kBeams), 0);
  EXPECT_EQ(store.Append(MakeRecord(1, 7, 1, kBeams), 0).status, AppendStatus::kDuplicate);
  EXPECT_EQ(store.Append(MakeRecord(1, 7, 0, kBeams), 0).status, AppendStatus::kDuplicate);
  EXPECT_EQ(store.Append(MakeRecord(1, 7, 2, kBeams), 0).status, AppendStatus::kStored);
  EXPECT_EQ(store.counters().duplicates, 2u);
  EXPECT_EQ(store.counters().records, 3u);
  EXPECT_EQ(store.counters().rejected, 0u);
}

TEST(ReplayEpisodeStore, AGapCutsTheEpisodeThere) {
  EpisodeStore store(kBeams);
  store.Append(MakeRecord(1, 7, 0, kBeams), 0);
  store.Append(MakeRecord(1, 7, 1, kBeams), 0);
  EXPECT_EQ(store.Append(MakeRecord(1, 7, 3, kBeams), 0).status, AppendStatus::kRejected);
  EXPECT_EQ(store.Append(MakeRecord(1, 7, 2, kBeams), 0).status, AppendStatus::kRejected);
  EXPECT_EQ(store.Find({1, 1, 0, 7})->size(), 2u);
  EXPECT_EQ(store.counters().gaps, 1u);
  EXPECT_EQ(store.counters().rejected, 2u);
  // An episode that does not start at step 0 is a gap too; other episodes are unaffected.
  EXPECT_EQ(store.Append(MakeRecord(1, 8, 1, kBeams), 0).status, AppendStatus::kRejected);
  EXPECT_EQ(store.Append(MakeRecord(1, 9, 0, kBeams), 0).status, AppendStatus::kStored);
  EXPECT_EQ(store.counters().gaps, 2u);
}

TEST(ReplayEpisodeStore, RejectsRecordsAfterTheEndAndWrongScans) {
  EpisodeStore store(kBeams);
  store.Append(MakeRecord(1, 7, 0, kBeams), 0);
  common::StepRecord last = MakeRecord(1, 7, 1, kBeams);
  last.terminal = true;
  store.Append(last, 0);
  EXPECT_EQ(store.Append(MakeRecord(1, 7, 2, kBeams), 0).status, AppendStatus::kRejected);
  EXPECT_EQ(store.Append(MakeRecord(1, 9, 0, kBeams + 1), 0).status, AppendStatus::kRejected);
  EXPECT_EQ(store.counters().rejected, 2u);
  EXPECT_EQ(store.counters().gaps, 0u);
}

TEST(ReplayEpisodeStore, ReleasingTheLastTransitionFreesTheEpisode) {
  EpisodeStore store(kBeams);
  Episode* e = store.Append(MakeRecord(1, 7, 0, kBeams), 5).episode;
  store.Append(MakeRecord(1, 7, 1, kBeams), 6);
  store.Append(MakeRecord(1, 7, 2, kBeams), 6);
  store.Append(MakeRecord(2, 7, 0, kBeams), 6);
  EXPECT_EQ(store.MinLiveOrigin(), 5u);
  store.ReleaseTransition(e);
  EXPECT_NE(store.Find({1, 1, 0, 7}), nullptr);
  store.ReleaseTransition(e);
  EXPECT_EQ(store.Find({1, 1, 0, 7}), nullptr);
  EXPECT_EQ(store.counters().records, 1u);
  EXPECT_EQ(store.counters().episodes, 1u);
  EXPECT_EQ(store.MinLiveOrigin(), 6u);
}

}  // namespace
TEST(ReplayEpisodeStore, EpisodesWithoutATransitionAreFreedOldestFirstPastTheBound) {
  EpisodeStore store(kBeams, 3);
  // Five senders that stop after record 0, each in a segment of its own.
  for (uint64_t e = 1; e <= 5; ++e) store.Append(MakeRecord(1, e, 0, kBeams), 10 + e);
  EXPECT_EQ(store.counters().episodes, 3u);
  EXPECT_EQ(store.counters().headless_freed, 2u);
  EXPECT_EQ(store.Find({1, 1, 0, 1}), nullptr);
  EXPECT_EQ(store.MinLiveOrigin(), std::optional<uint64_t>(13)) << "segments 11, 12 unpinned";
  // A freed one's next record finds no episode (a gap); a kept one goes on.
  EXPECT_EQ(store.Append(MakeRecord(1, 2, 1, kBeams), 0).status, AppendStatus::kRejected);
  EXPECT_EQ(store.Append(MakeRecord(1, 3, 1, kBeams), 0).status, AppendStatus::kStored);
  // With a transition, episode 3 no longer counts: three new starts free 4 and 5, never 3.
  for (uint64_t e = 6; e <= 8; ++e) store.Append(MakeRecord(1, e, 0, kBeams), 20 + e);
  EXPECT_NE(store.Find({1, 1, 0, 3}), nullptr);
  EXPECT_EQ(store.Find({1, 1, 0, 4}), nullptr);
  EXPECT_EQ(store.Find({1, 1, 0, 5}), nullptr);
  EXPECT_NE(store.Find({1, 1, 0, 6}), nullptr);
  EXPECT_EQ(store.counters().episodes, 4u);
  EXPECT_EQ(store.counters().records, 5u);
  EXPECT_EQ(store.counters().headless_freed, 4u);
  EXPECT_THROW(EpisodeStore(kBeams, 0), std::invalid_argument);
}

}  // namespace socnav::replay
