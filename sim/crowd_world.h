#pragma once
// A Bullet-backed crowd world: static obstacles, kinematic differential-drive agents, holonomic
// pedestrians (sim/pedestrian_crowd.h), 2D lasers.
// One world per thread: Debian's Bullet is built without BT_THREADSAFE.

#include <cstddef>
#include <memory>
#include <random>
#include <vector>

#include "idl/config.pb.h"
#include "sim/agent_state.h"
#include "sim/kinematics.h"
#include "sim/laser_geometry.h"
#include "sim/pedestrian_crowd.h"
#include "sim/scenario.h"

namespace socnav::sim {

class CrowdWorld {
 public:
  CrowdWorld(const config::SimConfig& sim, const config::LaserConfig& laser);
  ~CrowdWorld();
  CrowdWorld(const CrowdWorld&) = delete;
  CrowdWorld& operator=(const CrowdWorld&) = delete;

  // Starts an episode on `layout`; `seed` drives the laser noise. Rebuilds the collision world.
  void Reset(const ScenarioLayout& layout, uint64_t seed);

  // Advances one step of sim.step_s: the pedestrians' velocities are chosen from the state before
  // the step; running agents take commands[i] through the velocity limits and move, the
  // pedestrians move; then collisions (obstacles, walls, other running agents, pedestrians), goal
  // arrival and the time limit are checked in that order. Finished agents stop and leave the
  // world (they are no longer seen or hit); pedestrians never leave it and never stop for a
  // collision. Requires commands.size() == agents().size().
  void Step(const std::vector<Velocity>& commands);

  // Casts agent i's laser (beam layout of BeamAngles) into `out`; never hits agent i itself.
  // Other running agents and the pedestrians are discs of their radius.
  void Scan(std::size_t agent, Scan* out);

  // Distance from agent i's centre to the nearest surface of another running agent or a
  // pedestrian whose centre lies within the laser's field of view and range (+inf when none):
  // the paper's d_ped.
  double NearestDynamicDistance(std::size_t agent) const;

  // Smallest surface-to-surface distance from agent i to any other running agent or pedestrian
  // (+inf if none).
  double MinSeparation(std::size_t agent) const;

  const std::vector<AgentState>& agents() const { return agents_; }
  const std::vector<PedestrianState>& pedestrians() const { return crowd_.pedestrians(); }
  const ScenarioLayout& layout() const { return layout_; }
  // Simulated seconds since Reset.
  double time_s() const { return time_s_; }
  // True when no agent is running.
  bool done() const;

 private:
  struct Bullet;
  config::SimConfig sim_;
  config::LaserConfig laser_;
  VelocityLimits limits_;
  std::vector<double> beam_angles_;
  ScenarioLayout layout_;
  std::vector<AgentState> agents_;
  PedestrianCrowd crowd_;
  double time_s_ = 0.0;
  std::mt19937_64 noise_rng_;
  std::unique_ptr<Bullet> bullet_;
};

}  // namespace socnav::sim
