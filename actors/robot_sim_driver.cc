#include "actors/robot_sim_driver.h"

#include "sim/agent_state.h"
#include "sim/scripted_policy.h"

namespace socnav::actors {

SimRobotDriver::SimRobotDriver(const config::Config& cfg, uint64_t seed)
    : laser_(cfg.laser()), limits_(sim::LimitsFromConfig(cfg.sim())), env_(cfg, seed) {
  env_.Reset();
}

RobotSensors SimRobotDriver::Read() {
  const sim::AgentObservation& obs = env_.observation(0);
  return {obs.scan, obs.odom, obs.velocity, obs.goal_local};
}

void SimRobotDriver::Apply(const sim::Velocity& command) {
  commands_.assign(env_.num_agents(), sim::Velocity{});
  commands_[0] = command;
  for (std::size_t i = 1; i < commands_.size(); ++i) {
    commands_[i] = sim::GoalSeekingCommand(env_.observation(i), laser_, limits_);
  }
  env_.Step(commands_);
}

bool SimRobotDriver::EpisodeOver() const {
  return env_.world().agents()[0].status != sim::AgentStatus::kRunning || env_.done();
}

void SimRobotDriver::Reset() { env_.Reset(); }

}  // namespace socnav::actors
