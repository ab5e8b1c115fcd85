#pragma once
// ORCA pedestrians: optimal reciprocal collision avoidance (van den Berg, Guy, Lin, Manocha,
// "Reciprocal n-body collision avoidance", ISRR 2011), with RVO2's treatment of neighbours and
// of polygon obstacles, and static discs. Each agent takes half of the avoidance of every other
// agent and all of an obstacle's; velocities are holonomic.

#include <Eigen/Core>
#include <vector>

#include "sim/orca_program.h"
#include "sim/pedestrian_geometry.h"

namespace socnav::sim {

// How every ORCA agent looks around. Defaults are CrowdNav's (crowd_sim/envs/policy/orca.py).
struct OrcaParams {
  double neighbor_dist_m = 10.0;     // centre-to-centre range of the agents taken into account
  int max_neighbors = 10;            // the nearest this many of them
  double time_horizon_s = 5.0;       // how far ahead collisions with agents are avoided
  double time_horizon_obst_s = 5.0;  // the same for static obstacles
  double safety_margin_m = 0.01;     // added to every agent's radius (CrowdNav's 0.01)
};

// Throws std::invalid_argument naming the first parameter out of range.
void ValidateOrcaParams(const OrcaParams& params);

// One agent's state. Defaults are CrowdNav's humans (radius 0.3 m, 1 m/s).
struct OrcaAgent {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  Eigen::Vector2d preferred_velocity = Eigen::Vector2d::Zero();  // e.g. GoalSeekingVelocity
  double radius = 0.3;
  double max_speed = 1.0;
};

// Throws std::invalid_argument naming agent `index`'s first field out of range.
void ValidateOrcaAgent(const OrcaAgent& agent, std::size_t index);

// Static obstacles prepared for ORCA: polygons as chains of directed edges whose vertices know
// their neighbours and convexity (RVO2's obstacle list), discs as they are.
class OrcaObstacles {
 public:
  // Validates `obstacles` (ValidateObstacles) and prepares them.
  explicit OrcaObstacles(const PedestrianObstacles& obstacles = {});

  // The half-planes that keep `agent` out of every obstacle within reach for `time_horizon_s`,
  // appended to `lines`, nearest obstacle first.
  void AppendLines(const OrcaAgent& agent, double radius, double time_horizon_s,
                   std::vector<OrcaLine>* lines) const;

 private:
  struct Vertex {
    Eigen::Vector2d point;
    Eigen::Vector2d unit_dir;  // along the edge to the next vertex
    std::size_t next = 0;
    std::size_t prev = 0;
    bool convex = true;
  };
  void AppendEdgeLine(const OrcaAgent& agent, double radius, double inv_horizon, std::size_t first,
                      std::vector<OrcaLine>* lines) const;

  std::vector<Vertex> vertices_;
  std::vector<CircleObstacle> circles_;
};

// Every agent's new velocity for one step of `time_step_s`, all from the same snapshot of
// `agents`; the i-th velocity belongs to agents[i].
std::vector<Eigen::Vector2d> OrcaVelocities(const std::vector<OrcaAgent>& agents,
                                            const OrcaObstacles& obstacles,
                                            const OrcaParams& params, double time_step_s);

// Sets every agent's velocity to its ORCA velocity and moves it by velocity × `time_step_s`.
void OrcaStep(const OrcaObstacles& obstacles, const OrcaParams& params, double time_step_s,
              std::vector<OrcaAgent>* agents);

}  // namespace socnav::sim
