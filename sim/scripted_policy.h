#pragma once
// Hand-written policies for first looks and baselines: a random one and a goal seeker.

#include <random>

#include "idl/config.pb.h"
#include "sim/crowd_env.h"
#include "sim/kinematics.h"

namespace socnav::sim {

// Uniform actions in [-1, 1]^2 mapped to commands (what MBPO's warm-up does).
Velocity RandomCommand(std::mt19937_64& rng, const VelocityLimits& limits);

// Turns toward the goal and drives at it, slowing down and veering away when the laser sees
// something close ahead; a baseline that reaches goals in open space, not a social navigator.
Velocity GoalSeekingCommand(const AgentObservation& obs, const config::LaserConfig& laser,
                            const VelocityLimits& limits);

}  // namespace socnav::sim
