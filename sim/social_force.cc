#include "sim/social_force.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace socnav::sim {
namespace {

void Require(bool ok, const std::string& what, double value, const char* rule) {
  if (!ok) throw std::invalid_argument(fmt::format("{} = {}: {}", what, value, rule));
}

// Push of magnitude (strength / range)·exp(-gap / range), the force of the potential
// strength·exp(-gap / range), along the unit vector `away`.
Eigen::Vector2d Repulsion(double strength, double range, double gap, const Eigen::Vector2d& away) {
  return strength / range * std::exp(-gap / range) * away;
}

// The unit vector from the obstacle's nearest point towards `p` (outwards even from inside).
Eigen::Vector2d AwayFrom(const ObstacleContact& contact, const Eigen::Vector2d& p) {
  const Eigen::Vector2d offset = p - contact.nearest;
  const double norm = offset.norm();
  if (norm == 0.0) return Eigen::Vector2d::Zero();
  return (contact.signed_distance < 0.0 ? -1.0 : 1.0) * offset / norm;
}

}  // namespace

void ValidateSocialForceParams(const SocialForceParams& p) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  const auto not_negative = [](double x) { return std::isfinite(x) && x >= 0.0; };
  Require(positive(p.relaxation_time_s), "social_force relaxation_time_s", p.relaxation_time_s,
          "must be finite and positive");
  Require(not_negative(p.agent_strength), "social_force agent_strength", p.agent_strength,
          "must be finite and not negative");
  Require(positive(p.agent_range_m), "social_force agent_range_m", p.agent_range_m,
          "must be finite and positive");
  Require(not_negative(p.obstacle_strength), "social_force obstacle_strength", p.obstacle_strength,
          "must be finite and not negative");
  Require(positive(p.obstacle_range_m), "social_force obstacle_range_m", p.obstacle_range_m,
          "must be finite and positive");
  Require(p.field_of_view_deg > 0.0 && p.field_of_view_deg <= 360.0,
          "social_force field_of_view_deg", p.field_of_view_deg, "must be in (0, 360]");
  Require(p.behind_weight >= 0.0 && p.behind_weight <= 1.0, "social_force behind_weight",
          p.behind_weight, "must be in [0, 1]");
}

void ValidateSocialForceAgent(const SocialForceAgent& a, std::size_t index) {
  const std::string name = fmt::format("social_force agent {} ", index);
  Require(std::isfinite(a.radius) && a.radius > 0.0, name + "radius", a.radius,
          "must be finite and positive");
  Require(std::isfinite(a.preferred_speed) && a.preferred_speed >= 0.0, name + "preferred_speed",
          a.preferred_speed, "must be finite and not negative");
  Require(std::isfinite(a.max_speed) && a.max_speed >= 0.0, name + "max_speed", a.max_speed,
          "must be finite and not negative");
  if (!a.position.allFinite() || !a.velocity.allFinite() || !a.goal.allFinite()) {
    throw std::invalid_argument(name + "has a non-finite position, velocity or goal");
  }
}

std::vector<Eigen::Vector2d> SocialForceAccelerations(const std::vector<SocialForceAgent>& agents,
                                                      const PedestrianObstacles& obstacles,
                                                      const SocialForceParams& params) {
  ValidateSocialForceParams(params);
  ValidateObstacles(obstacles);
  for (std::size_t i = 0; i < agents.size(); ++i) ValidateSocialForceAgent(agents[i], i);
  const double cos_half_view = std::cos(params.field_of_view_deg * M_PI / 360.0);
  std::vector<Eigen::Vector2d> accelerations(agents.size());
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const SocialForceAgent& self = agents[i];
    const Eigen::Vector2d desired =
        GoalSeekingVelocity(self.position, self.goal, self.preferred_speed);
    const double desired_speed = desired.norm();
    const Eigen::Vector2d heading =
        desired_speed > 0.0 ? Eigen::Vector2d(desired / desired_speed) : Eigen::Vector2d::Zero();
    Eigen::Vector2d a = (desired - self.velocity) / params.relaxation_time_s;
    for (std::size_t j = 0; j < agents.size(); ++j) {
      if (j == i) continue;
      const Eigen::Vector2d offset = self.position - agents[j].position;
      const double distance = offset.norm();
      if (distance == 0.0) continue;  // no direction to push along
      const Eigen::Vector2d away = offset / distance;
      const bool in_view = heading.dot(-away) >= cos_half_view;
      const double weight = in_view ? 1.0 : params.behind_weight;
      const double gap = distance - self.radius - agents[j].radius;
      a += weight * Repulsion(params.agent_strength, params.agent_range_m, gap, away);
    }
    const auto push_from = [&](const ObstacleContact& contact) {
      a += Repulsion(params.obstacle_strength, params.obstacle_range_m,
                     contact.signed_distance - self.radius, AwayFrom(contact, self.position));
    };
    for (const PolygonObstacle& polygon : obstacles.polygons) {
      push_from(ContactWith(polygon, self.position));
    }
    for (const CircleObstacle& circle : obstacles.circles) {
      push_from(ContactWith(circle, self.position));
    }
    accelerations[i] = a;
  }
  return accelerations;
}

void SocialForceStep(const PedestrianObstacles& obstacles, const SocialForceParams& params,
                     double time_step_s, std::vector<SocialForceAgent>* agents) {
  Require(std::isfinite(time_step_s) && time_step_s > 0.0, "social_force time_step_s", time_step_s,
          "must be finite and positive");
  const std::vector<Eigen::Vector2d> accelerations =
      SocialForceAccelerations(*agents, obstacles, params);
  for (std::size_t i = 0; i < agents->size(); ++i) {
    SocialForceAgent& agent = (*agents)[i];
    agent.velocity += accelerations[i] * time_step_s;
    const double speed = agent.velocity.norm();
    if (speed > agent.max_speed) agent.velocity *= agent.max_speed / speed;
    agent.position += agent.velocity * time_step_s;
  }
}

}  // namespace socnav::sim
