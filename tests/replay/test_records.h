#pragma once
// Synthetic StepRecords for the replay tests: values derived from the ids so any mix-up shows.

#include <cstdint>
#include <vector>

#include "replay/step_record.h"

namespace socnav::replay::testing_records {

inline StepRecord MakeRecord(uint32_t actor, uint64_t episode, uint32_t step, uint32_t beams,
                             uint32_t agent = 0) {
  StepRecord r;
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
inline std::vector<StepRecord> MakeEpisode(uint32_t actor, uint64_t episode, uint32_t steps,
                                           uint32_t beams, uint32_t agent = 0) {
  std::vector<StepRecord> out;
  for (uint32_t k = 0; k < steps; ++k) out.push_back(MakeRecord(actor, episode, k, beams, agent));
  if (!out.empty()) out.back().terminal = true;
  return out;
}

}  // namespace socnav::replay::testing_records
