#pragma once
// The actor-sized TransitionBatch shared by socnav_bench_dds and socnav_dds_perf.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/step_record.h"

namespace socnav::bench {

inline constexpr uint32_t kBatchSteps = 32;
inline constexpr uint32_t kBeams = 360;

// `steps` plausible steps of one actor with `beams`-range scans.
inline std::vector<common::StepRecord> ActorSteps(uint32_t steps, uint32_t beams) {
  std::vector<common::StepRecord> out(steps);
  for (uint32_t i = 0; i < steps; ++i) {
    common::StepRecord& r = out[i];
    r.actor = 1;
    r.agent = i % 4;
    r.episode = i / 4;
    r.step = i;
    r.scan_mm.resize(beams);
    for (uint32_t b = 0; b < beams; ++b) r.scan_mm[b] = static_cast<uint16_t>(210 + 7 * b + i);
    r.pose = {0.1f * i, -0.05f * i, 0.01f * i};
    r.velocity = {0.5f, 0.1f};
    r.goal_local = {3.0f, 1.0f};
    r.action = {0.2f, -0.3f};
    r.reward = 0.07f;
    r.policy_version = 3;
  }
  return out;
}

// The XCDR1 size of such a TransitionBatch on the wire (payload after the 4-byte encapsulation
// header), to give ddsperf the same sample size.
inline std::size_t BatchWireBytes(uint32_t steps, uint32_t beams) {
  std::size_t off = 0;
  auto put = [&off](std::size_t bytes, std::size_t align) {
    off = (off + align - 1) / align * align + bytes;
  };
  put(4, 4);  // actor
  put(8, 8);  // sequence_number
  put(4, 4);  // beams
  // Each column: its length, then steps x width elements of `bytes` each.
  auto column = [&put, steps](std::size_t width, std::size_t bytes) {
    put(4, 4);
    put(steps * width * bytes, bytes);
  };
  column(1, 4);      // world
  column(1, 4);      // agent
  column(1, 8);      // episode
  column(1, 4);      // step
  column(3, 4);      // pose
  column(2, 4);      // velocity
  column(2, 4);      // goal_local
  column(2, 4);      // action
  column(1, 4);      // reward
  column(1, 1);      // terminal
  column(1, 1);      // truncated
  column(1, 8);      // policy_version
  column(beams, 2);  // scan_mm
  return off;
}

}  // namespace socnav::bench
