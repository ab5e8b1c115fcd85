#pragma once
// Synthetic StepRecords for the replay tests: values derived from the ids so any mix-up shows.

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "common/step_record.h"

namespace socnav::replay::testing_records {

// A record whose values follow from its ids.
inline common::StepRecord MakeRecord(uint32_t actor, uint64_t episode, uint32_t step,
                                     uint32_t beams, uint32_t agent = 0) {
  common::StepRecord r;
  r.actor = actor;
  r.world = 1;
  r.agent = agent;
  r.episode = episode;
  r.step = step;
  r.scan_mm.resize(beams);
  for (uint32_t i = 0; i < beams; ++i) {
    r.scan_mm[i] = static_cast<uint16_t>((1000 + 7 * i + 13 * step + 101 * episode) % 4000);
  }
  r.pose = {0.1f * step, 0.01f * step, 0.02f * step};
  r.velocity = {0.5f, 0.1f * step};
  r.goal_local = {3.0f - 0.1f * step, 0.5f};
  r.action = {step >= 1 ? 0.25f : 0.0f, -0.5f};
  r.reward = step >= 1 ? 0.1f * step : 0.0f;
  r.policy_version = 100 + step;
  return r;
}

// Records 0 .. steps - 1 of one episode, the last one terminal.
inline std::vector<common::StepRecord> MakeEpisode(uint32_t actor, uint64_t episode, uint32_t steps,
                                                   uint32_t beams, uint32_t agent = 0) {
  std::vector<common::StepRecord> out;
  for (uint32_t k = 0; k < steps; ++k) out.push_back(MakeRecord(actor, episode, k, beams, agent));
  if (!out.empty()) out.back().terminal = true;
  return out;
}

// A record with every field drawn from `rng` (action in [-1, 1], scans of 210-4000 mm).
inline common::StepRecord RandomRecord(std::mt19937& rng, uint32_t actor, uint32_t step,
                                       uint32_t beams) {
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_int_distribution<int> mm(210, 4000);
  common::StepRecord r;
  r.actor = actor;
  r.world = rng() % 8;
  r.agent = rng() % 4;
  r.episode = (uint64_t{rng()} << 32) | rng();
  r.step = step;
  r.scan_mm.resize(beams);
  for (uint16_t& v : r.scan_mm) v = static_cast<uint16_t>(mm(rng));
  r.pose = {10 * unit(rng), 10 * unit(rng), 3 * unit(rng)};
  r.velocity = {unit(rng), 1.5f * unit(rng)};
  r.goal_local = {5 * unit(rng), 5 * unit(rng)};
  r.action = {unit(rng), unit(rng)};
  r.reward = 20 * unit(rng);
  r.terminal = rng() % 2;
  r.truncated = rng() % 2;
  r.policy_version = rng() % 1000;
  return r;
}

// Expects `a` and `b` to agree on every field.
inline void ExpectSameRecord(const common::StepRecord& a, const common::StepRecord& b) {
  EXPECT_EQ(a.actor, b.actor);
  EXPECT_EQ(a.world, b.world);
  EXPECT_EQ(a.agent, b.agent);
  EXPECT_EQ(a.episode, b.episode);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.scan_mm, b.scan_mm);
  EXPECT_EQ(a.pose, b.pose);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.goal_local, b.goal_local);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.terminal, b.terminal);
  EXPECT_EQ(a.truncated, b.truncated);
  EXPECT_EQ(a.policy_version, b.policy_version);
}

}  // namespace socnav::replay::testing_records
