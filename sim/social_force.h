#pragma once
// Social-force pedestrians (Helbing & Molnár, "Social force model for pedestrian dynamics",
// Phys. Rev. E 51, 4282, 1995): each agent relaxes towards its desired velocity and is pushed
// away from other agents and from obstacles by exponentially decaying forces; agents behind
// count less. Distances are measured between body surfaces (the paper's agents are points).

#include <Eigen/Core>
#include <vector>

#include "sim/pedestrian_geometry.h"

namespace socnav::sim {

// The model's constants; defaults are Helbing & Molnár 1995's (τ, V⁰, σ, U⁰, R, 2φ, c).
struct SocialForceParams {
  double relaxation_time_s = 0.5;   // τ: how fast the desired velocity is taken up
  double agent_strength = 2.1;      // V⁰ in m²/s²: the agents' repulsive potential at contact
  double agent_range_m = 0.3;       // σ: its decay length
  double obstacle_strength = 10.0;  // U⁰ in m²/s²: the obstacles' repulsive potential at contact
  double obstacle_range_m = 0.2;    // R: its decay length
  double field_of_view_deg = 200.0;  // 2φ: agents outside it push with weight behind_weight
  double behind_weight = 0.5;        // c
};

// Throws std::invalid_argument naming the first parameter out of range.
void ValidateSocialForceParams(const SocialForceParams& params);

// One agent's state. Defaults: CrowdNav's humans (0.3 m, 1 m/s), and the paper's speed cap of
// 1.3 times the preferred speed.
struct SocialForceAgent {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  double radius = 0.3;
  double preferred_speed = 1.0;
  double max_speed = 1.3;
};

// Throws std::invalid_argument naming agent `index`'s first field out of range.
void ValidateSocialForceAgent(const SocialForceAgent& agent, std::size_t index);

// Every agent's acceleration (m/s²) from the same snapshot of `agents`: the driving term towards
// GoalSeekingVelocity plus the repulsion of every other agent and every obstacle.
std::vector<Eigen::Vector2d> SocialForceAccelerations(const std::vector<SocialForceAgent>& agents,
                                                      const PedestrianObstacles& obstacles,
                                                      const SocialForceParams& params);

// One semi-implicit Euler step of `time_step_s`: velocity += acceleration × dt, capped at the
// agent's max_speed, then position += velocity × dt.
void SocialForceStep(const PedestrianObstacles& obstacles, const SocialForceParams& params,
                     double time_step_s, std::vector<SocialForceAgent>* agents);

}  // namespace socnav::sim
