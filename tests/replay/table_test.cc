#include <gtest/gtest.h>

#include <random>

#include "replay/env_table.h"
#include "replay/model_table.h"
#include "test_records.h"

namespace socnav::replay {
namespace {

using testing_records::MakeEpisode;
using testing_records::MakeRecord;

TableOptions Options(uint64_t max_items, uint64_t max_bytes = UINT64_MAX) {
  TableOptions o;
  o.name = "env";
  o.max_items = max_items;
  o.max_bytes = max_bytes;
  return o;
}

TEST(ReplayEnvTable, StoreAndSampleRoundTrip) {
  constexpr uint32_t kFrames = 3;
  EnvTable table(Options(100), 8, kFrames);
  const std::vector<common::StepRecord> records = MakeEpisode(2, 5, 6, 8);
  EXPECT_EQ(table.Insert(records, 0), 5u);
  EXPECT_EQ(table.size(), 5u);
  // Keys 0..4 are transitions 1..5; transition 1 has frames {0, 1}, transition 5 {2, 3, 4, 5}.
  const TransitionSample first = table.Get(0);
  EXPECT_EQ(first.step, 1u);
  ASSERT_EQ(first.frames.size(), 2u);
  EXPECT_EQ(first.frames[0].scan_mm, records[0].scan_mm);
  const TransitionSample last = table.Get(4);
  EXPECT_EQ(last.step, 5u);
  ASSERT_EQ(last.frames.size(), kFrames + 1);
  for (uint32_t i = 0; i <= kFrames; ++i) {
    EXPECT_EQ(last.frames[i].scan_mm, records[2 + i].scan_mm);
    EXPECT_EQ(last.frames[i].pose, records[2 + i].pose);
  }
  EXPECT_EQ(last.obs_velocity, records[4].velocity);
  EXPECT_EQ(last.obs_goal, records[4].goal_local);
  EXPECT_EQ(last.next_velocity, records[5].velocity);
  EXPECT_EQ(last.next_goal, records[5].goal_local);
  EXPECT_EQ(last.action, records[5].action);
  EXPECT_EQ(last.reward, records[5].reward);
  EXPECT_TRUE(last.terminal);
  EXPECT_FALSE(last.truncated);
  EXPECT_EQ(last.policy_version, records[5].policy_version);
  EXPECT_EQ(last.actor, 2u);
  EXPECT_EQ(last.episode, 5u);
  EXPECT_THROW(table.Get(5), std::out_of_range);

  std::mt19937_64 rng(1);
  const std::vector<uint64_t> keys = table.SampleKeys(16, rng);
  for (uint64_t key : keys) EXPECT_LT(key, 5u);
  EXPECT_EQ(table.counters().samples, 16u);
  EXPECT_EQ(table.limiter().counters().samples, 16);
}

TEST(ReplayEnvTable, CountsDuplicatesAndRejects) {
  EnvTable table(Options(100), 8, 3);
  table.Insert(MakeEpisode(1, 1, 3, 8), 0);
  table.Insert({MakeRecord(1, 1, 2, 8), MakeRecord(1, 2, 4, 8)}, 0);
  const TableCounters c = table.counters();
  EXPECT_EQ(c.inserts, 2u);
  EXPECT_EQ(c.dropped_duplicates, 1u);
  EXPECT_EQ(c.rejected, 1u);
}

TEST(ReplayEnvTable, FifoEvictionByItemsReleasesEpisodes) {
  EnvTable table(Options(6), 8, 3);
  table.Insert(MakeEpisode(1, 1, 5, 8), 0);  // transitions 0..3
  table.Insert(MakeEpisode(1, 2, 5, 8), 1);  // 4..7: evicts 0, 1
  EXPECT_EQ(table.size(), 6u);
  EXPECT_EQ(table.counters().evictions, 2u);
  EXPECT_NE(table.store().Find({1, 1, 0, 1}), nullptr);
  EXPECT_THROW(table.Get(1), std::out_of_range);
  EXPECT_EQ(table.Get(2).episode, 1u);
  table.Insert(MakeEpisode(1, 3, 3, 8), 2);  // 8, 9: evicts 2, 3 -> episode 1 is gone
  EXPECT_EQ(table.store().Find({1, 1, 0, 1}), nullptr);
  EXPECT_EQ(table.store().counters().episodes, 2u);
  EXPECT_EQ(table.store().counters().records, 8u);
  EXPECT_EQ(table.store().MinLiveOrigin(), 1u);
  EXPECT_EQ(table.Get(4).episode, 2u);
  EXPECT_EQ(table.limiter().counters().deletes, 4);
}

TEST(ReplayEnvTable, FifoEvictionByBytesAndBytesPerAgentStep) {
  constexpr uint32_t kBeams = 360;
  constexpr uint32_t kSteps = 50;
  EnvTable probe(Options(1u << 30), kBeams, 10);
  probe.Insert(MakeEpisode(1, 1, kSteps, kBeams), 0);
  const uint64_t episode_bytes = probe.bytes();
  EXPECT_LE(episode_bytes / kSteps, 1024u) << "bytes per stored agent-step";
  EXPECT_EQ(probe.counters().bytes, episode_bytes);

  // Room for 3.5 episodes: the fourth evicts the first episode's transitions, then its storage.
  EnvTable table(Options(1u << 30, episode_bytes * 7 / 2), kBeams, 10);
  for (uint64_t e = 1; e <= 4; ++e) table.Insert(MakeEpisode(1, e, kSteps, kBeams), e);
  EXPECT_LE(table.bytes(), episode_bytes * 7 / 2);
  EXPECT_EQ(table.store().Find({1, 1, 0, 1}), nullptr);
  EXPECT_NE(table.store().Find({1, 1, 0, 2}), nullptr);
  EXPECT_EQ(table.store().counters().episodes, 3u);
  EXPECT_EQ(table.bytes(), 3 * episode_bytes);
  EXPECT_EQ(table.size(), 3u * (kSteps - 1));
  EXPECT_EQ(table.counters().evictions, kSteps - 1);
  EXPECT_LE(table.counters().bytes / table.store().counters().records, 1024u);
}

TEST(ReplayModelTable, StoresVersionedBlobsWithFifoEviction) {
  TableOptions o = Options(3, 25);
  o.name = "model";
  ModelTable table(o);
  for (uint64_t i = 0; i < 4; ++i) {
    table.Insert({std::string(5, static_cast<char>('a' + i)), i, 10 + i});
  }
  EXPECT_EQ(table.size(), 3u);
  EXPECT_EQ(table.bytes(), 15u);
  EXPECT_EQ(table.Get(1).data, "bbbbb");
  EXPECT_EQ(table.Get(3).policy_version, 13u);
  table.Insert({std::string(20, 'z'), 4, 14});  // 35 bytes: evicts two by bytes
  EXPECT_EQ(table.size(), 2u);
  EXPECT_EQ(table.bytes(), 25u);
  EXPECT_EQ(table.counters().evictions, 3u);
  EXPECT_THROW(table.Get(2), std::out_of_range);
}

}  // namespace
}  // namespace socnav::replay
