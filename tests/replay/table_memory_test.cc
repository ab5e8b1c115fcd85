// The replay tables keep their items in stores of their own: what those take from the process
// heap covers the items (the model table's with little over their bytes), stops growing once a
// table is full and turns over, and goes back when the table goes.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <memory_resource>
#include <string>

#include "counting_resource.h"
#include "replay/env_table.h"
#include "replay/model_table.h"
#include "test_records.h"

namespace socnav::replay {
namespace {

using testing_memory::CountingResource;
using testing_records::MakeEpisode;

TableOptions Options(const std::string& name, uint64_t max_items) {
  TableOptions o;
  o.name = name;
  o.max_items = max_items;
  return o;
}

TEST(ReplayTableMemory, ModelItemsLiveEndToEndInStorageThatStopsGrowingOnceTheTableTurnsOver) {
  constexpr uint64_t kCapacity = 10000;
  constexpr std::size_t kItemBytes = 845;  // one quickstart imagined transition
  CountingResource upstream;
  std::size_t warm = 0;
  {
    ModelTable table(Options("model", kCapacity), &upstream);
    auto item = [&](uint64_t n) {
      return ImaginedItem{std::string(kItemBytes, static_cast<char>('a' + n % 26)), n, 7};
    };
    uint64_t key = 0;
    auto insert = [&](uint64_t n) {
      for (uint64_t i = 0; i < n; ++i) key = table.Insert(item(table.counters().inserts));
    };
    insert(2 * kCapacity);
    warm = upstream.held();
    EXPECT_GE(warm, kCapacity * kItemBytes);
    // The bytes end to end in 1 MiB blocks (one more being filled, one spare), the index on top.
    EXPECT_LE(warm, kCapacity * kItemBytes + (std::size_t{3} << 20) + kCapacity * 64);
    insert(20 * kCapacity);
    EXPECT_EQ(upstream.held(), warm) << "the pool grew while the full table turned over";
    EXPECT_EQ(table.size(), kCapacity);
    const ImaginedItem newest = table.Get(key);
    EXPECT_EQ(newest.data, item(key).data);
    EXPECT_EQ(newest.model_version, key);
  }
  EXPECT_EQ(upstream.held(), 0u);
}

TEST(ReplayTableMemory, EpisodesLiveInThePoolWhichStopsGrowingOnceTheTableTurnsOver) {
  constexpr uint64_t kCapacity = 1000;
  constexpr uint32_t kBeams = 90;
  constexpr uint32_t kSteps = 51;  // 50 transitions per episode
  CountingResource upstream;
  {
    EnvTable table(Options("env", kCapacity), kBeams, 3, &upstream);
    uint64_t episode = 0;
    auto insert = [&](uint64_t episodes) {
      for (uint64_t i = 0; i < episodes; ++i, ++episode) {
        ASSERT_EQ(table.Insert(MakeEpisode(episode % 4, episode, kSteps, kBeams), episode),
                  kSteps - 1);
      }
    };
    insert(2 * kCapacity / (kSteps - 1));
    const std::size_t warm = upstream.held();
    EXPECT_GE(warm, kCapacity * kBeams * sizeof(uint16_t));
    insert(30 * kCapacity / (kSteps - 1));
    EXPECT_EQ(upstream.held(), warm) << "the pool grew while the full table turned over";
    EXPECT_EQ(table.size(), kCapacity);
    EXPECT_EQ(table.store().counters().episodes, kCapacity / (kSteps - 1));
  }
  EXPECT_EQ(upstream.held(), 0u);
}

// What the env table's pool takes from upstream once episodes of each of `lengths` records, in
// that order, have each turned a full table over twice.
std::size_t PoolAfterEpisodesOf(std::initializer_list<uint32_t> lengths) {
  constexpr uint64_t kCapacity = 4000;
  constexpr uint32_t kBeams = 90;
  CountingResource upstream;
  EnvTable table(Options("env", kCapacity), kBeams, 3, &upstream);
  uint64_t episode = 0;
  for (const uint32_t steps : lengths) {
    for (uint64_t stored = 0; stored < 2 * kCapacity; stored += steps - 1, ++episode) {
      table.Insert(MakeEpisode(episode % 4, episode, steps, kBeams), episode);
    }
  }
  EXPECT_EQ(table.size(), kCapacity);
  return upstream.held();
}

TEST(ReplayTableMemory, EpisodesOfChangingLengthsTakeNoMoreThanTheMostDemandingLengthAlone) {
  // A policy that learns changes how long its episodes run. Were an episode's steps one block
  // that grows with it, every length would leave blocks of its own size in the pool after the
  // table had moved on to other lengths (the replay grew so for as long as it ran); in blocks of
  // one size, what the pool holds stays what the lengths seen so far need at most.
  std::size_t most_demanding = 0;
  for (const uint32_t steps : {3u, 9u, 33u, 129u, 513u}) {
    most_demanding = std::max(most_demanding, PoolAfterEpisodesOf({steps}));
  }
  EXPECT_LE(PoolAfterEpisodesOf({3, 9, 33, 129, 513}), most_demanding * 11 / 10);
  EXPECT_LE(PoolAfterEpisodesOf({513, 129, 33, 9, 3}), most_demanding * 11 / 10);
}

}  // namespace
}  // namespace socnav::replay
