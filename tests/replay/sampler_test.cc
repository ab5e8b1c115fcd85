#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "replay/fifo_sampler.h"
#include "replay/uniform_sampler.h"

namespace socnav::replay {
namespace {

// Pearson's chi-square statistic of `draws` samples against a uniform distribution over `keys`.
double ChiSquare(Sampler& sampler, const std::set<uint64_t>& keys, int draws, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::map<uint64_t, int> hits;
  for (int i = 0; i < draws; ++i) {
    const uint64_t key = sampler.Sample(rng);
    EXPECT_EQ(keys.count(key), 1u) << "sampled a key that is not live: " << key;
    ++hits[key];
  }
  const double expected = static_cast<double>(draws) / keys.size();
  double chi2 = 0.0;
  for (uint64_t key : keys) chi2 += (hits[key] - expected) * (hits[key] - expected) / expected;
  return chi2;
}

TEST(ReplayUniformSampler, SamplesLiveKeysUniformly) {
  UniformSampler sampler;
  std::set<uint64_t> keys;
  for (uint64_t k = 0; k < 40; ++k) {
    sampler.Insert(k);
    keys.insert(k);
  }
  // 39 degrees of freedom: mean 39, sd 8.8; 90 is a loose bound that a seeded run stays under.
  EXPECT_LT(ChiSquare(sampler, keys, 200000, 1), 90.0);
  // Delete every third key (middle, first, last positions all exercised) and sample again.
  for (uint64_t k = 0; k < 40; k += 3) {
    EXPECT_TRUE(sampler.Delete(k));
    keys.erase(k);
  }
  EXPECT_TRUE(sampler.Delete(38));
  keys.erase(38);
  EXPECT_FALSE(sampler.Delete(38));
  EXPECT_FALSE(sampler.Delete(1000));
  EXPECT_EQ(sampler.size(), keys.size());
  EXPECT_LT(ChiSquare(sampler, keys, 100000, 2), 75.0);  // 25 dof
}

TEST(ReplayUniformSampler, DeleteSwapsInPlaceUnderChurn) {
  UniformSampler sampler;
  std::vector<uint64_t> live;
  std::mt19937_64 rng(3);
  uint64_t next = 0;
  for (int round = 0; round < 20000; ++round) {
    if (live.empty() || rng() % 3 != 0) {
      sampler.Insert(next);
      live.push_back(next++);
    } else {
      const std::size_t i = rng() % live.size();
      ASSERT_TRUE(sampler.Delete(live[i]));
      live[i] = live.back();
      live.pop_back();
    }
    ASSERT_EQ(sampler.size(), live.size());
  }
  const std::set<uint64_t> keys(live.begin(), live.end());
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(keys.count(sampler.Sample(rng)), 1u);
  for (uint64_t key : live) ASSERT_TRUE(sampler.Delete(key));
  EXPECT_EQ(sampler.size(), 0u);
  EXPECT_THROW(sampler.Sample(rng), std::out_of_range);
  EXPECT_THROW((sampler.Insert(1), sampler.Insert(1)), std::invalid_argument);
}

TEST(ReplayFifoSampler, AlwaysTheOldestLiveKey) {
  FifoSampler sampler;
  std::mt19937_64 rng(1);
  EXPECT_THROW(sampler.Sample(rng), std::out_of_range);
  for (uint64_t k = 10; k < 15; ++k) sampler.Insert(k);
  EXPECT_EQ(sampler.Sample(rng), 10u);
  EXPECT_EQ(sampler.Sample(rng), 10u);
  EXPECT_TRUE(sampler.Delete(12));
  EXPECT_TRUE(sampler.Delete(10));
  EXPECT_EQ(sampler.Sample(rng), 11u);
  EXPECT_TRUE(sampler.Delete(11));
  EXPECT_EQ(sampler.Sample(rng), 13u);
  EXPECT_FALSE(sampler.Delete(12));
  EXPECT_EQ(sampler.size(), 2u);
  EXPECT_THROW(sampler.Insert(13), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::replay
