#pragma once
// Differential-drive (unicycle) kinematics with per-step velocity-change limits.

#include "idl/config.pb.h"
#include "sim/geometry.h"

namespace socnav::sim {

// Linear (m/s) and angular (rad/s) velocity of a differential-drive agent.
struct Velocity {
  double v = 0.0;
  double w = 0.0;
};

struct VelocityLimits {
  double max_v = 1.0;   // v in [0, max_v]
  double max_w = 1.5;   // w in [-max_w, max_w]
  double max_dv = 0.05; // |v' - v| per step
  double max_dw = 0.1;  // |w' - w| per step
};

// The limits configured in `sim`.
VelocityLimits LimitsFromConfig(const config::SimConfig& sim);

// The velocity an agent moving at `current` reaches when commanded `command` for one step.
Velocity ApplyLimits(const Velocity& current, const Velocity& command, const VelocityLimits& limits);

// The pose after moving at constant `vel` for `dt` seconds along the exact arc.
Pose2 IntegrateUnicycle(const Pose2& pose, const Velocity& vel, double dt);

// Maps a policy output a in [-1, 1]^2 to a command: v = (a0 + 1)/2 · max_v, w = a1 · max_w.
Velocity ActionToCommand(double a0, double a1, const VelocityLimits& limits);

}  // namespace socnav::sim
