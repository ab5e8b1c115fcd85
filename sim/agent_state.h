#pragma once
// The state of one simulated agent or pedestrian, as the world, metrics and renderers see it.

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
  bool hit_pedestrian = false;  // kCollided with a pedestrian among what it touched
  double path_length = 0.0;
};

// A pedestrian: a holonomic disc walking to its goal by ORCA or social force. It never leaves the
// world; once at its goal it stands there (stepping aside only when others push).
struct PedestrianState {
  Vec2 position;
  Vec2 velocity;  // world frame, m/s
  Vec2 goal;
  double radius = 0.3;
  double preferred_speed = 1.0;  // m/s
};

}  // namespace socnav::sim
