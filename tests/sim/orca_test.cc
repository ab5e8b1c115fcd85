#include "sim/orca.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "tests/support/circle_crossing.h"

namespace socnav::sim {
namespace {

using ::testing::HasSubstr;

constexpr double kStep = 0.25;  // CrowdNav's time step

struct Walker {
  OrcaAgent agent;
  Eigen::Vector2d goal;
};

OrcaAgent AgentAt(const Eigen::Vector2d& position) {
  OrcaAgent a;
  a.position = position;
  return a;
}

// Steps `walkers` towards their goals for `steps` steps; `visit` sees the agents after each.
template <typename Visit>
void Walk(std::vector<Walker>* walkers, const OrcaObstacles& obstacles, int steps, Visit visit) {
  const OrcaParams params;
  std::vector<OrcaAgent> agents;
  for (const Walker& w : *walkers) agents.push_back(w.agent);
  for (int s = 0; s < steps; ++s) {
    for (std::size_t i = 0; i < agents.size(); ++i) {
      agents[i].preferred_velocity =
          GoalSeekingVelocity(agents[i].position, (*walkers)[i].goal, agents[i].max_speed);
    }
    OrcaStep(obstacles, params, kStep, &agents);
    visit(agents);
  }
  for (std::size_t i = 0; i < agents.size(); ++i) (*walkers)[i].agent = agents[i];
}

double MinSeparation(const std::vector<OrcaAgent>& agents) {
  double gap = INFINITY;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    for (std::size_t j = i + 1; j < agents.size(); ++j) {
      gap = std::min(gap, (agents[i].position - agents[j].position).norm() - agents[i].radius -
                              agents[j].radius);
    }
  }
  return gap;
}

TEST(PedestrianGeometry, SignedDistancesToBoxesWallsSegmentsAndDiscs) {
  PedestrianObstacles box;
  box.polygons.push_back(BoxPolygon({1.0, 0.0}, M_PI / 2, 0.5, 0.25));  // 0.5 x 1.0 after turning
  EXPECT_NEAR(ObstacleDistance(box, {2.0, 0.0}), 0.75, 1e-12);
  EXPECT_NEAR(ObstacleDistance(box, {1.0, 0.7}), 0.2, 1e-12);
  EXPECT_NEAR(ObstacleDistance(box, {1.1, 0.0}), -0.15, 1e-12);
  PedestrianObstacles walls;
  walls.polygons.push_back(ArenaWalls(4.0, 2.0));
  EXPECT_NEAR(ObstacleDistance(walls, {1.5, 0.0}), 0.5, 1e-12);
  EXPECT_NEAR(ObstacleDistance(walls, {2.5, 0.0}), -0.5, 1e-12);
  PedestrianObstacles segment_and_disc;
  segment_and_disc.polygons.push_back({{{0.0, 0.0}, {2.0, 0.0}}});
  segment_and_disc.circles.push_back({{0.0, 3.0}, 0.5});
  EXPECT_NEAR(ObstacleDistance(segment_and_disc, {1.0, -0.4}), 0.4, 1e-12);
  EXPECT_NEAR(ObstacleDistance(segment_and_disc, {0.0, 2.0}), 0.5, 1e-12);
  EXPECT_NEAR(ObstacleDistance(segment_and_disc, {0.0, 2.9}), -0.4, 1e-12);
  EXPECT_EQ(ObstacleDistance({}, {0.0, 0.0}), INFINITY);
}

TEST(GoalSeekingVelocity, WalksAtThePreferredSpeedAndArrivesWithinTheLastSecond) {
  EXPECT_NEAR(
      (GoalSeekingVelocity({0.0, 0.0}, {3.0, 4.0}, 1.2) - Eigen::Vector2d(0.72, 0.96)).norm(), 0.0,
      1e-12);
  EXPECT_NEAR((GoalSeekingVelocity({0.0, 0.0}, {0.3, 0.4}, 1.2) - Eigen::Vector2d(0.3, 0.4)).norm(),
              0.0, 1e-12);
  EXPECT_EQ(GoalSeekingVelocity({1.0, 1.0}, {1.0, 1.0}, 1.0), Eigen::Vector2d::Zero());
}

TEST(OrcaProgram, KeepsThePreferredVelocityWhenPermittedAndProjectsItOtherwise) {
  // Permitted: y >= 0.2 (the left of a line along +x through (0, 0.2)).
  const std::vector<OrcaLine> lines = {{{0.0, 0.2}, {1.0, 0.0}}};
  Eigen::Vector2d v = SolveOrcaProgram(lines, 0, 1.0, {0.3, 0.5});
  EXPECT_NEAR(v.x(), 0.3, 1e-12);
  EXPECT_NEAR(v.y(), 0.5, 1e-12);
  v = SolveOrcaProgram(lines, 0, 1.0, {0.3, -0.5});
  EXPECT_NEAR(v.x(), 0.3, 1e-12);
  EXPECT_NEAR(v.y(), 0.2, 1e-12);
  // The speed disc caps it.
  v = SolveOrcaProgram(lines, 0, 1.0, {3.0, 4.0});
  EXPECT_NEAR(v.norm(), 1.0, 1e-12);
}

TEST(OrcaProgram, KeepsHardLinesAndSpreadsTheViolationOfSoftOnes) {
  // Hard: y >= 0.1. Soft and contradictory: y >= 0.6 and y <= 0.4; the least worst is y = 0.5.
  const std::vector<OrcaLine> lines = {
      {{0.0, 0.1}, {1.0, 0.0}}, {{0.0, 0.6}, {1.0, 0.0}}, {{0.0, 0.4}, {-1.0, 0.0}}};
  const Eigen::Vector2d v = SolveOrcaProgram(lines, 1, 1.0, {0.0, -1.0});
  EXPECT_NEAR(v.y(), 0.5, 1e-9);
  // Hard y <= -0.2 wins over soft y >= 0.6.
  const std::vector<OrcaLine> hard_first = {{{0.0, -0.2}, {-1.0, 0.0}}, {{0.0, 0.6}, {1.0, 0.0}}};
  EXPECT_LE(SolveOrcaProgram(hard_first, 1, 1.0, {0.0, 1.0}).y(), -0.2 + 1e-9);
}

// Exactly head on, every ORCA line stays square to the line between them and the two stop face
// to face (RVO2 does the same; CrowdNav's ORCA has a commented-out perturbation for it): the
// set-ups below are 2 cm off.
TEST(Orca, HeadOnAgentsPassWithoutCollisionAndReachTheirGoals) {
  std::vector<Walker> walkers = {{AgentAt({-4.0, 0.02}), {4.0, 0.02}},
                                 {AgentAt({4.0, 0.0}), {-4.0, 0.0}}};
  double gap = INFINITY;
  double max_lateral = 0.0;
  Walk(&walkers, OrcaObstacles(), 100, [&](const std::vector<OrcaAgent>& agents) {
    gap = std::min(gap, MinSeparation(agents));
    max_lateral = std::max(max_lateral, std::abs(agents[0].position.y()));
  });
  EXPECT_GE(gap, 0.0);
  EXPECT_GT(max_lateral, 0.2);  // they stepped aside rather than stopping
  for (const Walker& w : walkers) EXPECT_LT((w.agent.position - w.goal).norm(), 0.05);
}

TEST(Orca, HeadOnPathsArePointSymmetric) {
  std::vector<Walker> walkers = {{AgentAt({-3.0, 0.01}), {3.0, 0.01}},
                                 {AgentAt({3.0, -0.01}), {-3.0, -0.01}}};
  double max_lateral = 0.0;
  Walk(&walkers, OrcaObstacles(), 60, [&](const std::vector<OrcaAgent>& agents) {
    EXPECT_NEAR(agents[0].position.x(), -agents[1].position.x(), 1e-9);
    EXPECT_NEAR(agents[0].position.y(), -agents[1].position.y(), 1e-9);
    max_lateral = std::max(max_lateral, std::abs(agents[0].position.y()));
  });
  EXPECT_GT(max_lateral, 0.2);
}

// A scene with no symmetry of its own: three agents, a box, a disc and a segment.
struct Scene {
  std::vector<Walker> walkers;
  PedestrianObstacles obstacles;
};

Scene LopsidedScene() {
  Scene scene;
  scene.walkers = {{AgentAt({-4.0, 0.7}), {4.0, -0.4}},
                   {AgentAt({3.5, 1.3}), {-3.8, 0.2}},
                   {AgentAt({0.4, -3.5}), {-0.3, 3.6}}};
  scene.walkers[1].agent.radius = 0.25;
  scene.walkers[2].agent.max_speed = 1.2;
  scene.obstacles.polygons = {BoxPolygon({0.5, 0.9}, 0.4, 0.5, 0.3),
                              {{{-1.5, -1.0}, {-0.5, -1.6}}}};
  scene.obstacles.circles = {{{-1.8, 1.2}, 0.35}};
  return scene;
}

// `scene` reflected in the x axis; polygons reverse their vertices to keep their inside.
Scene Mirrored(Scene scene) {
  const auto flip = [](Eigen::Vector2d* v) { v->y() = -v->y(); };
  for (Walker& w : scene.walkers) {
    flip(&w.agent.position);
    flip(&w.goal);
  }
  for (PolygonObstacle& p : scene.obstacles.polygons) {
    for (Eigen::Vector2d& v : p.vertices) flip(&v);
    std::reverse(p.vertices.begin(), p.vertices.end());
  }
  for (CircleObstacle& c : scene.obstacles.circles) flip(&c.center);
  return scene;
}

TEST(Orca, MirroredSceneGivesMirroredPaths) {
  Scene scene = LopsidedScene();
  Scene mirror = Mirrored(scene);
  std::vector<std::vector<OrcaAgent>> paths;
  Walk(&scene.walkers, OrcaObstacles(scene.obstacles), 60,
       [&](const std::vector<OrcaAgent>& agents) { paths.push_back(agents); });
  std::size_t step = 0;
  double max_deviation = 0.0;
  Walk(&mirror.walkers, OrcaObstacles(mirror.obstacles), 60,
       [&](const std::vector<OrcaAgent>& agents) {
         for (std::size_t i = 0; i < agents.size(); ++i) {
           EXPECT_NEAR(agents[i].position.x(), paths[step][i].position.x(), 1e-9);
           EXPECT_NEAR(agents[i].position.y(), -paths[step][i].position.y(), 1e-9);
           max_deviation = std::max(max_deviation, std::abs(paths[step][i].position.y() -
                                                            paths.front()[i].position.y()));
         }
         ++step;
       });
  EXPECT_GT(max_deviation, 0.5);  // the paths went somewhere, so the comparison means something
}

TEST(Orca, StaticObstaclesAreNeverEntered) {
  PedestrianObstacles obstacles;
  obstacles.polygons.push_back(BoxPolygon({0.0, 0.0}, 0.3, 0.6, 0.4));
  obstacles.polygons.push_back(ArenaWalls(10.0, 10.0));
  // An L, whose inner corner is concave.
  obstacles.polygons.push_back(
      {{{2.0, -3.0}, {4.0, -3.0}, {4.0, -2.5}, {2.5, -2.5}, {2.5, -1.0}, {2.0, -1.0}}});
  obstacles.polygons.push_back({{{-3.0, -2.0}, {-2.0, -3.0}}});  // a lone segment
  obstacles.circles.push_back({{0.0, 3.0}, 0.5});
  std::vector<Walker> walkers = {
      {AgentAt({-4.0, 0.05}), {4.0, 0.0}},    // straight through the box
      {AgentAt({-4.0, 3.02}), {4.0, 3.0}},    // straight through the disc
      {AgentAt({3.0, 4.0}), {6.0, 4.0}},      // goal beyond the wall
      {AgentAt({4.6, -1.5}), {3.0, -2.8}},    // into the L's pocket
      {AgentAt({-4.0, -3.4}), {-0.5, -2.35}}  // across the segment, near its end
  };
  const OrcaObstacles orca_obstacles(obstacles);
  double closest = INFINITY;
  Walk(&walkers, orca_obstacles, 100, [&](const std::vector<OrcaAgent>& agents) {
    for (const OrcaAgent& a : agents) {
      closest = std::min(closest, ObstacleDistance(obstacles, a.position) - a.radius);
    }
  });
  EXPECT_GE(closest, -1e-9);
  EXPECT_LT(closest, 0.05);  // someone pressed against an obstacle
  EXPECT_LT((walkers[0].agent.position - walkers[0].goal).norm(), 0.05);
  EXPECT_LT((walkers[1].agent.position - walkers[1].goal).norm(), 0.05);
  EXPECT_GT(walkers[2].agent.position.x(), 4.6);  // against the wall, not through it
  EXPECT_LT((walkers[4].agent.position - walkers[4].goal).norm(), 0.05);
}

TEST(Orca, TenHumansCrossingACircleNeverCollideOver100Episodes) {
  int arrived = 0;
  for (int episode = 0; episode < 100; ++episode) {
    std::mt19937_64 rng(1000 + episode);
    std::vector<Walker> walkers;
    for (const test_support::Crossing& c : test_support::CircleCrossing(10, 0.3, 4.0, rng)) {
      walkers.push_back({AgentAt(c.start), c.goal});
    }
    double gap = INFINITY;
    Walk(&walkers, OrcaObstacles(), 100,  // CrowdNav's 25 s
         [&](const std::vector<OrcaAgent>& agents) { gap = std::min(gap, MinSeparation(agents)); });
    EXPECT_GE(gap, 0.0) << "episode " << episode;
    for (const Walker& w : walkers) arrived += (w.agent.position - w.goal).norm() < 0.1;
  }
  EXPECT_GE(arrived, 990);  // not safe by standing still
}

TEST(Orca, BadParametersAreRejectedByName) {
  const auto message = [](auto&& call) {
    try {
      call();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  const OrcaObstacles none;
  const std::vector<OrcaAgent> agents = {AgentAt({0.0, 0.0}), AgentAt({2.0, 0.0})};
  const auto velocities_with = [&](OrcaParams p, std::vector<OrcaAgent> a, double step) {
    return [=, &none] { OrcaVelocities(a, none, p, step); };
  };
  OrcaParams p;
  p.time_horizon_s = 0.0;
  EXPECT_THAT(message(velocities_with(p, agents, kStep)), HasSubstr("time_horizon_s"));
  p = {};
  p.time_horizon_obst_s = -1.0;
  EXPECT_THAT(message(velocities_with(p, agents, kStep)), HasSubstr("time_horizon_obst_s"));
  p = {};
  p.neighbor_dist_m = -0.5;
  EXPECT_THAT(message(velocities_with(p, agents, kStep)), HasSubstr("neighbor_dist_m"));
  p = {};
  p.max_neighbors = -1;
  EXPECT_THAT(message(velocities_with(p, agents, kStep)), HasSubstr("max_neighbors"));
  p = {};
  p.safety_margin_m = -0.01;
  EXPECT_THAT(message(velocities_with(p, agents, kStep)), HasSubstr("safety_margin_m"));
  EXPECT_THAT(message(velocities_with({}, agents, 0.0)), HasSubstr("time_step_s"));
  std::vector<OrcaAgent> bad = agents;
  bad[1].radius = -0.3;
  EXPECT_THAT(message(velocities_with({}, bad, kStep)), HasSubstr("agent 1 radius"));
  bad = agents;
  bad[0].max_speed = -1.0;
  EXPECT_THAT(message(velocities_with({}, bad, kStep)), HasSubstr("agent 0 max_speed"));
  bad = agents;
  bad[0].position.x() = NAN;
  EXPECT_THAT(message(velocities_with({}, bad, kStep)), HasSubstr("non-finite position"));
  PedestrianObstacles obstacles;
  obstacles.polygons.push_back({{{1.0, 1.0}}});
  EXPECT_THAT(message([&] { (void)OrcaObstacles(obstacles); }),
              HasSubstr("polygon 0 has 1 vertices"));
  obstacles.polygons = {{{{0.0, 0.0}, {1.0, 0.0}, {1.0, 0.0}}}};
  EXPECT_THAT(message([&] { (void)OrcaObstacles(obstacles); }),
              HasSubstr("polygon 0 repeats vertex 1"));
  obstacles.polygons.clear();
  obstacles.circles.push_back({{0.0, 0.0}, 0.0});
  EXPECT_THAT(message([&] { (void)OrcaObstacles(obstacles); }), HasSubstr("circle 0 radius"));
}

}  // namespace
}  // namespace socnav::sim
