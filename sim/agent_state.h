#pragma once
// The state of one simulated agent, as the world, metrics and renderers see it.

#include "sim/geometry.h"
#include "sim/kinematics.h"

namespace socnav::sim {

enum class AgentStatus { kRunning, kArrived, kCollided, kTimedOut };

struct AgentState {
  Pose2 pose;         // ground truth = noise-free odometry
  Velocity velocity;  // after the velocity limits
  Vec2 goal;
  double radius = 0.25;
  AgentStatus status = AgentStatus::kRunning;
  double path_length = 0.0;
};

}  // namespace socnav::sim
