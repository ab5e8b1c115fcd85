#pragma once
// Replay step records from simulator observations, as an actor publishes them, for tests that
// build replay data without DDS.

#include <cstdint>

#include "common/step_record.h"
#include "idl/config.pb.h"
#include "sim/crowd_env.h"
#include "sim/scan_codec.h"

namespace socnav::test_support {

// Record `step` of `agent`'s episode `episode` in world `world` of actor `actor`: the
// observation's scan in mm, odometry pose, velocity and local goal (action, reward and flags
// are the caller's).
inline common::StepRecord StepRecordOf(const sim::AgentObservation& obs, const config::Config& cfg,
                                       uint32_t actor, uint32_t world, uint32_t agent,
                                       uint64_t episode, uint32_t step) {
  common::StepRecord r;
  r.actor = actor;
  r.world = world;
  r.agent = agent;
  r.episode = episode;
  r.step = step;
  r.scan_mm = sim::ScanToMm(obs.scan, cfg.laser().range_max_m());
  r.pose = {static_cast<float>(obs.odom.x), static_cast<float>(obs.odom.y),
            static_cast<float>(obs.odom.yaw)};
  r.velocity = {static_cast<float>(obs.velocity.v), static_cast<float>(obs.velocity.w)};
  r.goal_local = {static_cast<float>(obs.goal_local.x), static_cast<float>(obs.goal_local.y)};
  return r;
}

}  // namespace socnav::test_support
