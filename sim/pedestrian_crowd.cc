#include "sim/pedestrian_crowd.h"

#include <cmath>

namespace socnav::sim {
namespace {

Eigen::Vector2d ToEigen(const Vec2& p) { return {p.x, p.y}; }

Vec2 ToVec2(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

// A differential-drive agent's velocity in the world frame.
Eigen::Vector2d WorldVelocity(const AgentState& agent) {
  return agent.velocity.v * Eigen::Vector2d(std::cos(agent.pose.yaw), std::sin(agent.pose.yaw));
}

}  // namespace

OrcaParams OrcaParamsFromConfig(const config::OrcaConfig& cfg) {
  OrcaParams p;
  p.neighbor_dist_m = cfg.neighbor_dist_m();
  p.max_neighbors = static_cast<int>(cfg.max_neighbors());
  p.time_horizon_s = cfg.time_horizon_s();
  p.time_horizon_obst_s = cfg.time_horizon_obst_s();
  p.safety_margin_m = cfg.safety_margin_m();
  return p;
}

SocialForceParams SocialForceParamsFromConfig(const config::SocialForceConfig& cfg) {
  SocialForceParams p;
  p.relaxation_time_s = cfg.relaxation_time_s();
  p.agent_strength = cfg.agent_strength();
  p.agent_range_m = cfg.agent_range_m();
  p.obstacle_strength = cfg.obstacle_strength();
  p.obstacle_range_m = cfg.obstacle_range_m();
  p.field_of_view_deg = cfg.field_of_view_deg();
  p.behind_weight = cfg.behind_weight();
  return p;
}

PedestrianObstacles PedestrianObstaclesOf(const ScenarioLayout& layout) {
  PedestrianObstacles out;
  for (const Obstacle& o : layout.obstacles) {
    const Eigen::Vector2d center(o.pose.x, o.pose.y);
    if (o.shape == ObstacleShape::kBox) {
      out.polygons.push_back(BoxPolygon(center, o.pose.yaw, o.half_x, o.half_y));
    } else {
      out.circles.push_back({center, o.radius});
    }
  }
  if (layout.walls) out.polygons.push_back(ArenaWalls(layout.width, layout.height));
  return out;
}

PedestrianCrowd::PedestrianCrowd(const config::PedestrianConfig& cfg)
    : cfg_(cfg),
      orca_(OrcaParamsFromConfig(cfg.orca())),
      social_force_(SocialForceParamsFromConfig(cfg.social_force())) {
  ValidateOrcaParams(orca_);
  ValidateSocialForceParams(social_force_);
}

void PedestrianCrowd::Reset(const ScenarioLayout& layout) {
  pedestrians_.clear();
  for (const PedestrianSpawn& spawn : layout.pedestrians) {
    PedestrianState p;
    p.position = spawn.start;
    p.goal = spawn.goal;
    p.radius = spawn.radius;
    p.preferred_speed = spawn.preferred_speed;
    pedestrians_.push_back(p);
  }
  orca_obstacles_.reset();
  if (pedestrians_.empty()) return;  // Step does nothing: no obstacles to build
  obstacles_ = PedestrianObstaclesOf(layout);
  if (cfg_.kind() == config::PedestrianConfig::ORCA) {
    orca_obstacles_ = std::make_unique<OrcaObstacles>(obstacles_);
  }
}

void PedestrianCrowd::Step(const std::vector<AgentState>& agents, double dt) {
  if (pedestrians_.empty()) return;
  std::vector<AgentState> visible;
  if (cfg_.visible()) {
    for (const AgentState& a : agents) {
      if (a.status == AgentStatus::kRunning) visible.push_back(a);
    }
  }
  if (cfg_.kind() == config::PedestrianConfig::ORCA) {
    StepOrca(visible, dt);
  } else {
    StepSocialForce(visible, dt);
  }
}

void PedestrianCrowd::StepOrca(const std::vector<AgentState>& visible, double dt) {
  std::vector<OrcaAgent> bodies;
  for (const PedestrianState& p : pedestrians_) {
    OrcaAgent a;
    a.position = ToEigen(p.position);
    a.velocity = ToEigen(p.velocity);
    a.preferred_velocity = GoalSeekingVelocity(a.position, ToEigen(p.goal), p.preferred_speed);
    a.radius = p.radius;
    a.max_speed = p.preferred_speed;
    bodies.push_back(a);
  }
  for (const AgentState& agent : visible) {
    OrcaAgent a;
    a.position = {agent.pose.x, agent.pose.y};
    a.velocity = WorldVelocity(agent);
    a.preferred_velocity = a.velocity;
    a.radius = agent.radius;
    a.max_speed = std::abs(agent.velocity.v);
    bodies.push_back(a);
  }
  const std::vector<Eigen::Vector2d> velocities =
      OrcaVelocities(bodies, *orca_obstacles_, orca_, dt);
  for (std::size_t i = 0; i < pedestrians_.size(); ++i) {
    PedestrianState& p = pedestrians_[i];
    p.velocity = ToVec2(velocities[i]);
    p.position = ToVec2(ToEigen(p.position) + velocities[i] * dt);
  }
}

void PedestrianCrowd::StepSocialForce(const std::vector<AgentState>& visible, double dt) {
  std::vector<SocialForceAgent> bodies;
  for (const PedestrianState& p : pedestrians_) {
    SocialForceAgent a;
    a.position = ToEigen(p.position);
    a.velocity = ToEigen(p.velocity);
    a.goal = ToEigen(p.goal);
    a.radius = p.radius;
    a.preferred_speed = p.preferred_speed;
    a.max_speed = cfg_.social_force_max_speed_factor() * p.preferred_speed;
    bodies.push_back(a);
  }
  for (const AgentState& agent : visible) {
    SocialForceAgent a;
    a.position = {agent.pose.x, agent.pose.y};
    a.velocity = WorldVelocity(agent);
    a.goal = a.position;
    a.radius = agent.radius;
    a.preferred_speed = 0.0;
    a.max_speed = std::abs(agent.velocity.v);
    bodies.push_back(a);
  }
  SocialForceStep(obstacles_, social_force_, dt, &bodies);
  for (std::size_t i = 0; i < pedestrians_.size(); ++i) {
    pedestrians_[i].position = ToVec2(bodies[i].position);
    pedestrians_[i].velocity = ToVec2(bodies[i].velocity);
  }
}

}  // namespace socnav::sim
