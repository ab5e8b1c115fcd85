#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "replay/selectors/fifo_selector.h"
#include "replay/selectors/uniform_selector.h"

namespace socnav::replay::selectors {
namespace {

// Pearson's chi-square statistic of `draws` samples against a uniform distribution over `keys`.
double ChiSquare(Selector& selector, const std::set<uint64_t>& keys, int draws, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::map<uint64_t, int> hits;
  for (int i = 0; i < draws; ++i) {
    const uint64_t key = selector.Select(rng);
    EXPECT_EQ(keys.count(key), 1u) << "sampled a key that is not live: " << key;
    ++hits[key];
  }
  const double expected = static_cast<double>(draws) / keys.size();
  double chi2 = 0.0;
  for (uint64_t key : keys) chi2 += (hits[key] - expected) * (hits[key] - expected) / expected;
  return chi2;
}

TEST(ReplayUniformSampler, SamplesLiveKeysUniformly) {
  UniformSelector selector;
  std::set<uint64_t> keys;
  for (uint64_t k = 0; k < 40; ++k) {
    selector.Insert(k);
    keys.insert(k);
  }
  // 39 degrees of freedom: mean 39, sd 8.8; 90 is a loose bound that a seeded run stays under.
  EXPECT_LT(ChiSquare(selector, keys, 200000, 1), 90.0);
  // Delete every third key (middle, first, last positions all exercised) and sample again.
  for (uint64_t k = 0; k < 40; k += 3) {
    EXPECT_TRUE(selector.Delete(k));
    keys.erase(k);
  }
  EXPECT_TRUE(selector.Delete(38));
  keys.erase(38);
  EXPECT_FALSE(selector.Delete(38));
  EXPECT_FALSE(selector.Delete(1000));
  EXPECT_EQ(selector.size(), keys.size());
  EXPECT_LT(ChiSquare(selector, keys, 100000, 2), 75.0);  // 25 dof
}

TEST(ReplayUniformSampler, DeleteSwapsInPlaceUnderChurn) {
  UniformSelector selector;
  std::vector<uint64_t> live;
  std::mt19937_64 rng(3);
  uint64_t next = 0;
  for (int round = 0; round < 20000; ++round) {
    if (live.empty() || rng() % 3 != 0) {
      selector.Insert(next);
      live.push_back(next++);
    } else {
      const std::size_t i = rng() % live.size();
      ASSERT_TRUE(selector.Delete(live[i]));
      live[i] = live.back();
      live.pop_back();
    }
    ASSERT_EQ(selector.size(), live.size());
  }
  const std::set<uint64_t> keys(live.begin(), live.end());
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(keys.count(selector.Select(rng)), 1u);
  for (uint64_t key : live) ASSERT_TRUE(selector.Delete(key));
  EXPECT_EQ(selector.size(), 0u);
  EXPECT_THROW(selector.Select(rng), std::out_of_range);
  EXPECT_THROW((selector.Insert(1), selector.Insert(1)), std::invalid_argument);
}

TEST(ReplayFifoSampler, AlwaysTheOldestLiveKey) {
  FifoSelector selector;
  std::mt19937_64 rng(1);
  EXPECT_THROW(selector.Select(rng), std::out_of_range);
  for (uint64_t k = 10; k < 15; ++k) selector.Insert(k);
  EXPECT_EQ(selector.Select(rng), 10u);
  EXPECT_EQ(selector.Select(rng), 10u);
  EXPECT_TRUE(selector.Delete(12));
  EXPECT_TRUE(selector.Delete(10));
  EXPECT_EQ(selector.Select(rng), 11u);
  EXPECT_TRUE(selector.Delete(11));
  EXPECT_EQ(selector.Select(rng), 13u);
  EXPECT_FALSE(selector.Delete(12));
  EXPECT_EQ(selector.size(), 2u);
  EXPECT_THROW(selector.Insert(13), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::replay::selectors
