#pragma once
// The robot's hardware seam (DESIGN §1: the robot is an actor whose world is real): what the
// control loop reads each tick and the command it sends. A sim-backed driver stands in for the
// real robot here; a hardware driver implements the same interface.

#include "sim/geometry.h"
#include "sim/kinematics.h"
#include "sim/laser_geometry.h"

namespace socnav::actors {

// One tick's sensor readings, in the robot's own frame where it matters.
struct RobotSensors {
  sim::Scan scan;          // metres per beam, the configured laser's geometry
  sim::Pose2 odom;         // odometry pose
  sim::Velocity velocity;  // measured velocity
  sim::Vec2 goal_local;    // the goal in the robot frame (x forward, y left), metres
};

class RobotDriver {
 public:
  virtual ~RobotDriver() = default;
  // The newest sensor readings.
  virtual RobotSensors Read() = 0;
  // Sends one velocity command (already within the velocity limits).
  virtual void Apply(const sim::Velocity& command) = 0;
  // Whether the current episode (the way to the current goal) has ended.
  virtual bool EpisodeOver() const = 0;
  // Starts the next episode (a new goal; in simulation a new scenario layout).
  virtual void Reset() = 0;
};

}  // namespace socnav::actors
