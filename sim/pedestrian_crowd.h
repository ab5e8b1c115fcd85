#pragma once
// The pedestrians of one CrowdWorld: their states and the model that walks them (sim/orca.h or
// sim/social_force.h, as sim.pedestrians.kind says) around the layout's obstacles and walls.

#include <memory>
#include <vector>

#include "idl/config.pb.h"
#include "sim/agent_state.h"
#include "sim/orca.h"
#include "sim/pedestrian_geometry.h"
#include "sim/scenario.h"
#include "sim/social_force.h"

namespace socnav::sim {

// The ORCA parameters of `cfg`.
OrcaParams OrcaParamsFromConfig(const config::OrcaConfig& cfg);

// The social-force parameters of `cfg`.
SocialForceParams SocialForceParamsFromConfig(const config::SocialForceConfig& cfg);

// The layout's static obstacles and, when it has them, its walls, as the pedestrian models see
// them: boxes as polygons, cylinders as discs, the arena's boundary as an enclosing wall.
PedestrianObstacles PedestrianObstaclesOf(const ScenarioLayout& layout);

class PedestrianCrowd {
 public:
  // Validates the model's parameters (std::invalid_argument naming the first one out of range).
  explicit PedestrianCrowd(const config::PedestrianConfig& cfg);

  // Places the layout's pedestrians at their starts, standing; its obstacles become theirs (when
  // it has pedestrians).
  void Reset(const ScenarioLayout& layout);

  // Moves every pedestrian by one step of `dt` seconds. All velocities come from the same
  // snapshot of the pedestrians and, when cfg.visible, of the running agents among `agents`
  // (taken as moving on at their velocity); agents are never moved here.
  void Step(const std::vector<AgentState>& agents, double dt);

  const std::vector<PedestrianState>& pedestrians() const { return pedestrians_; }

 private:
  void StepOrca(const std::vector<AgentState>& visible, double dt);
  void StepSocialForce(const std::vector<AgentState>& visible, double dt);

  config::PedestrianConfig cfg_;
  OrcaParams orca_;
  SocialForceParams social_force_;
  PedestrianObstacles obstacles_;
  std::unique_ptr<OrcaObstacles> orca_obstacles_;  // ORCA only, rebuilt by Reset
  std::vector<PedestrianState> pedestrians_;
};

}  // namespace socnav::sim
