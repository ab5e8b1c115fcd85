#pragma once
// One agent's step as actors publish it and the replay stores it: the raw scan (uint16 mm) and
// odometry, never materialized maps. Record k of an episode holds the observation after step k
// (k = 0: after reset) and, for k >= 1, the action taken at k-1 and what it earned; the
// transition (obs_{k-1}, action, reward, obs_k) is complete when record k is stored.

#include <array>
#include <cstdint>
#include <vector>

namespace socnav::common {

struct StepRecord {
  uint32_t actor = 0;
  uint32_t world = 0;
  uint32_t agent = 0;
  uint64_t episode = 0;  // unique per (actor, world, agent)
  uint32_t step = 0;     // k, contiguous from 0 within an episode
  std::vector<uint16_t> scan_mm;
  std::array<float, 3> pose{};        // odometry x, y (m), yaw (rad)
  std::array<float, 2> velocity{};    // v (m/s), w (rad/s)
  std::array<float, 2> goal_local{};  // goal in the agent frame, m
  std::array<float, 2> action{};      // policy output in [-1, 1] taken at step k-1 (k >= 1)
  float reward = 0.0f;                // reward for step k (k >= 1)
  bool terminal = false;              // arrival or collision at step k: no bootstrap
  bool truncated = false;             // time limit at step k: bootstrap
  uint64_t policy_version = 0;        // of the policy that chose `action`
};

}  // namespace socnav::common
