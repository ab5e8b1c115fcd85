#include "sim/social_force.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace socnav::sim {
namespace {

using ::testing::HasSubstr;

constexpr double kStep = 0.25;  // CrowdNav's time step

SocialForceAgent Walker(const Eigen::Vector2d& position, const Eigen::Vector2d& goal) {
  SocialForceAgent a;
  a.position = position;
  a.goal = goal;
  return a;
}

// Steps `agents` for `steps` steps; `visit` sees them after each.
template <typename Visit>
void Walk(std::vector<SocialForceAgent>* agents, const PedestrianObstacles& obstacles, int steps,
          Visit visit) {
  const SocialForceParams params;
  for (int s = 0; s < steps; ++s) {
    SocialForceStep(obstacles, params, kStep, agents);
    visit(*agents);
  }
}

double Gap(const SocialForceAgent& a, const SocialForceAgent& b) {
  return (a.position - b.position).norm() - a.radius - b.radius;
}

TEST(SocialForce, AgentAloneReachesItsGoalAtItsPreferredSpeed) {
  std::vector<SocialForceAgent> agents = {Walker({-5.0, 1.0}, {5.0, 1.0})};
  agents[0].preferred_speed = 1.2;
  agents[0].max_speed = 1.6;
  int cruising_steps = 0;
  Walk(&agents, {}, 60, [&](const std::vector<SocialForceAgent>& a) {
    const double remaining = (a[0].goal - a[0].position).norm();
    if (a[0].position.x() > -2.0 && remaining > 1.5) {  // past the start-up, before arrival
      EXPECT_NEAR(a[0].velocity.norm(), 1.2, 0.01);
      EXPECT_NEAR(a[0].velocity.y(), 0.0, 1e-12);
      ++cruising_steps;
    }
  });
  EXPECT_GT(cruising_steps, 10);
  EXPECT_LT((agents[0].position - agents[0].goal).norm(), 0.05);
  EXPECT_LT(agents[0].velocity.norm(), 0.1);
}

TEST(SocialForce, SpeedIsCappedAtMaxSpeed) {
  std::vector<SocialForceAgent> agents = {Walker({0.0, 0.0}, {10.0, 0.0})};
  agents[0].preferred_speed = 2.0;
  agents[0].max_speed = 0.8;
  Walk(&agents, {}, 20, [](const std::vector<SocialForceAgent>& a) {
    EXPECT_LE(a[0].velocity.norm(), 0.8 + 1e-12);
  });
  EXPECT_NEAR(agents[0].velocity.norm(), 0.8, 1e-9);
}

TEST(SocialForce, HeadOnAgentsKeepApart) {
  // Exactly head on the forces have no sideways part: they stop short of each other.
  for (const double offset : {0.0, 0.15}) {
    std::vector<SocialForceAgent> agents = {Walker({-4.0, 0.0}, {4.0, 0.0}),
                                            Walker({4.0, offset}, {-4.0, offset})};
    double gap = INFINITY;
    Walk(&agents, {}, 120,
         [&](const std::vector<SocialForceAgent>& a) { gap = std::min(gap, Gap(a[0], a[1])); });
    EXPECT_GT(gap, 0.0) << "offset " << offset;
    EXPECT_LT(gap, 1.0) << "offset " << offset;  // they did meet
    if (offset > 0.0) {  // and with a little offset they slip past each other
      EXPECT_LT((agents[0].position - agents[0].goal).norm(), 0.1);
      EXPECT_LT((agents[1].position - agents[1].goal).norm(), 0.1);
    }
  }
}

TEST(SocialForce, RepulsionDecaysExponentiallyAndCountsLessBehind) {
  const SocialForceParams params;
  // The agent walks along +x at its preferred speed: the driving term is zero.
  SocialForceAgent self = Walker({0.0, 0.0}, {20.0, 0.0});
  self.velocity = {1.0, 0.0};
  for (const double distance : {0.8, 1.5}) {
    const std::vector<SocialForceAgent> ahead = {self, Walker({distance, 0.0}, {20.0, 0.0})};
    const std::vector<SocialForceAgent> behind = {self, Walker({-distance, 0.0}, {20.0, 0.0})};
    const double expected =
        params.agent_strength / params.agent_range_m * std::exp(-(distance - 0.6) / 0.3);
    const Eigen::Vector2d from_ahead = SocialForceAccelerations(ahead, {}, params)[0];
    const Eigen::Vector2d from_behind = SocialForceAccelerations(behind, {}, params)[0];
    EXPECT_NEAR(from_ahead.x(), -expected, 1e-12);
    EXPECT_NEAR(from_behind.x(), params.behind_weight * expected, 1e-12);
    EXPECT_NEAR(from_ahead.y(), 0.0, 1e-12);
  }
  // An obstacle pushes along its normal with U0/R at contact.
  PedestrianObstacles wall;
  wall.polygons.push_back({{{-5.0, 0.5}, {5.0, 0.5}}});
  const Eigen::Vector2d a = SocialForceAccelerations({self}, wall, params)[0];
  EXPECT_NEAR(a.x(), 0.0, 1e-12);
  EXPECT_NEAR(a.y(), -params.obstacle_strength / params.obstacle_range_m * std::exp(-1.0), 1e-9);
}

TEST(SocialForce, StaticObstaclesAreNeverEntered) {
  PedestrianObstacles obstacles;
  obstacles.polygons.push_back(BoxPolygon({0.0, 0.0}, 0.3, 0.6, 0.4));
  obstacles.polygons.push_back(ArenaWalls(14.0, 12.0));
  obstacles.circles.push_back({{0.0, 3.0}, 0.5});
  // Forces from a disc straight ahead have no sideways part: the second agent comes 0.2 m off.
  std::vector<SocialForceAgent> agents = {Walker({-4.0, 0.05}, {4.0, 0.0}),
                                          Walker({-4.0, 3.2}, {4.0, 3.2}),
                                          Walker({3.0, -4.0}, {3.0, -8.0})};
  double closest = INFINITY;
  Walk(&agents, obstacles, 100, [&](const std::vector<SocialForceAgent>& a) {
    for (const SocialForceAgent& agent : a) {
      closest = std::min(closest, ObstacleDistance(obstacles, agent.position) - agent.radius);
    }
  });
  EXPECT_GT(closest, 0.0);
  EXPECT_LT(agents[2].position.y(), -4.9);  // went towards the wall and stopped short of it
  EXPECT_LT((agents[0].position - agents[0].goal).norm(), 0.2);
  EXPECT_LT((agents[1].position - agents[1].goal).norm(), 0.2);
}

TEST(SocialForce, MirroredSceneGivesMirroredPaths) {
  std::vector<SocialForceAgent> agents = {Walker({-4.0, 0.7}, {4.0, -0.4}),
                                          Walker({3.5, 1.3}, {-3.8, 0.2}),
                                          Walker({0.4, -3.5}, {-0.3, 3.6})};
  PedestrianObstacles obstacles;
  obstacles.polygons.push_back(BoxPolygon({0.5, 0.9}, 0.4, 0.5, 0.3));
  obstacles.circles.push_back({{-1.8, 1.2}, 0.35});
  std::vector<SocialForceAgent> mirror = agents;
  PedestrianObstacles mirror_obstacles = obstacles;
  for (SocialForceAgent& a : mirror) {
    a.position.y() = -a.position.y();
    a.goal.y() = -a.goal.y();
  }
  for (Eigen::Vector2d& v : mirror_obstacles.polygons[0].vertices) v.y() = -v.y();
  std::reverse(mirror_obstacles.polygons[0].vertices.begin(),
               mirror_obstacles.polygons[0].vertices.end());
  mirror_obstacles.circles[0].center.y() *= -1.0;
  const SocialForceParams params;
  double travelled = 0.0;
  for (int s = 0; s < 60; ++s) {
    SocialForceStep(obstacles, params, kStep, &agents);
    SocialForceStep(mirror_obstacles, params, kStep, &mirror);
    for (std::size_t i = 0; i < agents.size(); ++i) {
      EXPECT_NEAR(mirror[i].position.x(), agents[i].position.x(), 1e-9);
      EXPECT_NEAR(mirror[i].position.y(), -agents[i].position.y(), 1e-9);
    }
    travelled += agents[0].velocity.norm() * kStep;
  }
  EXPECT_GT(travelled, 5.0);
}

TEST(SocialForce, BadParametersAreRejectedByName) {
  const auto message = [](const SocialForceParams& p, const std::vector<SocialForceAgent>& a,
                          double step) {
    std::vector<SocialForceAgent> agents = a;
    try {
      SocialForceStep({}, p, step, &agents);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const std::vector<SocialForceAgent> agents = {Walker({0.0, 0.0}, {1.0, 0.0})};
  SocialForceParams p;
  p.relaxation_time_s = 0.0;
  EXPECT_THAT(message(p, agents, kStep), HasSubstr("relaxation_time_s"));
  p = {};
  p.agent_range_m = -0.3;
  EXPECT_THAT(message(p, agents, kStep), HasSubstr("agent_range_m"));
  p = {};
  p.obstacle_strength = -1.0;
  EXPECT_THAT(message(p, agents, kStep), HasSubstr("obstacle_strength"));
  p = {};
  p.field_of_view_deg = 400.0;
  EXPECT_THAT(message(p, agents, kStep), HasSubstr("field_of_view_deg"));
  p = {};
  p.behind_weight = 1.5;
  EXPECT_THAT(message(p, agents, kStep), HasSubstr("behind_weight"));
  EXPECT_THAT(message({}, agents, -0.1), HasSubstr("time_step_s"));
  std::vector<SocialForceAgent> bad = agents;
  bad[0].radius = -0.3;
  EXPECT_THAT(message({}, bad, kStep), HasSubstr("agent 0 radius"));
  bad = agents;
  bad[0].preferred_speed = NAN;
  EXPECT_THAT(message({}, bad, kStep), HasSubstr("agent 0 preferred_speed"));
}

}  // namespace
}  // namespace socnav::sim
