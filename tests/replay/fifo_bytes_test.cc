#include "replay/fifo_bytes.h"

#include <gtest/gtest.h>

#include <deque>
#include <stdexcept>
#include <string>
#include <string_view>

#include "counting_resource.h"

namespace socnav::replay {
namespace {

using testing_memory::CountingResource;

std::string Bytes(std::size_t n, std::size_t seed) {
  std::string s(n, '\0');
  for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>('a' + (seed * 7 + i) % 26);
  return s;
}

TEST(FifoBytes, KeepsEveryStringIntactAcrossBlocksInOrder) {
  CountingResource upstream;
  {
    FifoBytes store(100, &upstream);
    std::deque<std::pair<std::string, std::string_view>> held;
    std::size_t next = 0;
    // Lengths 0-59: several per block, some that do not fit a block's rest; one of 250, longer
    // than a block, gets a block of its own.
    for (int round = 0; round < 50; ++round) {
      for (int i = 0; i < 7; ++i, ++next) {
        const std::string s = Bytes(next == 40 ? 250 : next % 60, next);
        held.emplace_back(s, store.PushBack(s));
      }
      for (int i = 0; i < 5 && !held.empty(); ++i) {
        store.PopFront();
        held.pop_front();
      }
      ASSERT_EQ(store.size(), held.size());
      for (const auto& [want, got] : held) ASSERT_EQ(got, want);
    }
    while (!held.empty()) {
      store.PopFront();
      held.pop_front();
    }
    EXPECT_EQ(store.size(), 0u);
    EXPECT_THROW(store.PopFront(), std::logic_error);
    EXPECT_EQ(store.PushBack("again"), "again");
  }
  EXPECT_EQ(upstream.held(), 0u);
}

TEST(FifoBytes, ASteadyTurnoverReusesItsBlocksAndHoldsLittleOverItsBytes) {
  constexpr std::size_t kBlock = 4096;
  constexpr std::size_t kStrings = 1000;
  constexpr std::size_t kLength = 845;
  CountingResource upstream;
  FifoBytes store(kBlock, &upstream);
  const std::string s = Bytes(kLength, 1);
  for (std::size_t i = 0; i < kStrings; ++i) store.PushBack(s);
  const std::size_t allocations = upstream.allocations();
  for (std::size_t i = 0; i < 50 * kStrings; ++i) {
    store.PopFront();
    store.PushBack(s);
  }
  EXPECT_LE(upstream.allocations(), allocations + 1) << "more than the one spare block is new";
  // 4 strings per block: the strings' blocks, one being filled and the spare.
  EXPECT_LE(store.block_bytes_held(), (kStrings / 4 + 2) * kBlock);
  EXPECT_EQ(upstream.held(), store.block_bytes_held());
}

TEST(FifoBytes, RefusesAZeroBlockSize) { EXPECT_THROW(FifoBytes(0), std::invalid_argument); }

}  // namespace
}  // namespace socnav::replay
