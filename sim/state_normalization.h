#pragma once
// The policy's non-laser state, normalized to [0, 1] as the paper prescribes: shared by actors,
// the replay sampler, the world model's imagined states and the robot.

#include <array>

#include "sim/geometry.h"
#include "sim/kinematics.h"

namespace socnav::sim {

// Goals farther than this (metres) saturate the normalized distance at 1.
constexpr double kGoalNormDistance = 10.0;

// {v / max_v, (w + max_w) / (2 max_w)}, clamped to [0, 1].
std::array<float, 2> NormalizeVelocity(const Velocity& vel, const VelocityLimits& limits);

// {min(distance / kGoalNormDistance, 1), (bearing + pi) / (2 pi)} of a goal in the agent frame.
std::array<float, 2> NormalizeGoal(const Vec2& goal_local);

// Inverse of NormalizeVelocity (for imagined rollouts).
Velocity DenormalizeVelocity(const std::array<float, 2>& normalized, const VelocityLimits& limits);

// Inverse of NormalizeGoal for distances below kGoalNormDistance.
Vec2 DenormalizeGoal(const std::array<float, 2>& normalized);

}  // namespace socnav::sim
