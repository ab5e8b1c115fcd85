#pragma once
// A RobotDriver over the simulator: one CrowdEnv of the config's scenario mix in which agent 0
// is the robot and the other agents walk by the goal-seeking baseline. Each Apply advances the
// world by one sim.step_s, whatever the control rate.

#include <cstdint>
#include <vector>

#include "actors/robot_driver.h"
#include "idl/config.pb.h"
#include "sim/crowd_env.h"

namespace socnav::actors {

class SimRobotDriver : public RobotDriver {
 public:
  // A world for `cfg` seeded with `seed`, reset to its first episode.
  SimRobotDriver(const config::Config& cfg, uint64_t seed);

  RobotSensors Read() override;
  void Apply(const sim::Velocity& command) override;
  bool EpisodeOver() const override;
  void Reset() override;

  // The simulated world (for tests and inspection).
  const sim::CrowdEnv& env() const { return env_; }

 private:
  config::LaserConfig laser_;
  sim::VelocityLimits limits_;
  sim::CrowdEnv env_;
  std::vector<sim::Velocity> commands_;
};

}  // namespace socnav::actors
