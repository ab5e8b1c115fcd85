// Pedestrians in CrowdWorld: determinism, the lasers, collisions with agents, obstacles, speed
// caps, and rejected settings.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "sim/crowd_world.h"
#include "sim/pedestrian_crowd.h"
#include "sim/scenario.h"

namespace socnav::sim {
namespace {

using ::testing::HasSubstr;

config::LaserConfig Laser() {
  config::LaserConfig laser;
  laser.set_beams(181);  // beam 90 points straight ahead
  laser.set_fov_min_deg(-90.0);
  laser.set_fov_max_deg(90.0);
  laser.set_range_max_m(4.0);
  return laser;
}

config::SimConfig WithPedestrians(config::PedestrianConfig::Kind kind, bool visible = false) {
  config::SimConfig sim;
  sim.mutable_pedestrians()->set_kind(kind);
  sim.mutable_pedestrians()->set_visible(visible);
  return sim;
}

ScenarioLayout Open(double size = 12.0) {
  ScenarioLayout layout;
  layout.width = size;
  layout.height = size;
  return layout;
}

AgentSpawn Agent(Pose2 start, Vec2 goal = {5.0, 5.0}) { return {start, goal, 0.25}; }

PedestrianSpawn Pedestrian(Vec2 start, Vec2 goal, double radius = 0.3, double speed = 1.0) {
  return {start, goal, radius, speed};
}

// Every pedestrian position over `steps` steps of a world drawn by the CROSSING generator with
// five ORCA pedestrians from `seed`, the agents standing still.
std::vector<double> CrossingTrajectories(uint64_t seed, int steps) {
  config::Config cfg;
  cfg.mutable_sim()->set_num_agents(2);
  cfg.mutable_sim()->mutable_pedestrians()->set_count(5);
  cfg.mutable_sim()->mutable_pedestrians()->set_radius_min_m(0.2);
  cfg.mutable_sim()->mutable_pedestrians()->set_preferred_speed_min(0.6);
  std::mt19937_64 rng(seed);
  const ScenarioLayout layout = MakeScenarioGenerator(config::CROSSING, cfg)->Generate(rng);
  EXPECT_EQ(layout.pedestrians.size(), 5u);
  CrowdWorld world(cfg.sim(), Laser());
  world.Reset(layout, seed);
  std::vector<double> out;
  for (int k = 0; k < steps; ++k) {
    world.Step(std::vector<Velocity>(world.agents().size()));
    for (const PedestrianState& p : world.pedestrians()) {
      out.insert(out.end(), {p.position.x, p.position.y, p.velocity.x, p.velocity.y});
    }
  }
  return out;
}

TEST(PedestrianWorld, SameSeedSameTrajectories) {
  const std::vector<double> a = CrossingTrajectories(5, 60);
  EXPECT_EQ(a, CrossingTrajectories(5, 60));
  EXPECT_NE(a, CrossingTrajectories(6, 60));
  ASSERT_FALSE(a.empty());
  // They walk: the first pedestrian has moved by the end.
  const std::vector<double> first = CrossingTrajectories(5, 1);
  EXPECT_GT(std::hypot(a[a.size() - 20] - first[0], a[a.size() - 19] - first[1]), 1.0);
}

TEST(PedestrianWorld, RadiusAndSpeedAreDrawnWithinTheRanges) {
  config::Config cfg;
  cfg.mutable_sim()->set_num_agents(1);
  cfg.mutable_sim()->set_num_obstacles(0);
  auto* peds = cfg.mutable_sim()->mutable_pedestrians();
  peds->set_count(6);
  peds->set_radius_min_m(0.2);
  peds->set_radius_max_m(0.4);
  peds->set_preferred_speed_min(0.5);
  peds->set_preferred_speed_max(1.5);
  std::mt19937_64 rng(3);
  const ScenarioLayout layout = MakeScenarioGenerator(config::RANDOM, cfg)->Generate(rng);
  ASSERT_EQ(layout.pedestrians.size(), 6u);
  EXPECT_EQ(ValidateLayout(layout, cfg.scenario().clearance_m()), "");
  for (const PedestrianSpawn& p : layout.pedestrians) {
    EXPECT_GE(p.radius, 0.2);
    EXPECT_LT(p.radius, 0.4);
    EXPECT_GE(p.preferred_speed, 0.5);
    EXPECT_LT(p.preferred_speed, 1.5);
  }
  EXPECT_NE(layout.pedestrians[0].radius, layout.pedestrians[1].radius);
}

TEST(PedestrianWorld, LaserSeesAPedestrianInFront) {
  CrowdWorld world(WithPedestrians(config::PedestrianConfig::ORCA), Laser());
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0})};
  layout.pedestrians = {Pedestrian({2.0, 0.0}, {2.0, 0.0})};
  world.Reset(layout, 1);
  Scan scan;
  world.Scan(0, &scan);
  EXPECT_NEAR(scan[90], 1.7, 1e-4);
  EXPECT_EQ(scan[0], 4.0f);  // to the right: nothing within range
  EXPECT_NEAR(world.NearestDynamicDistance(0), 1.7, 1e-12);
  EXPECT_NEAR(world.MinSeparation(0), 2.0 - 0.25 - 0.3, 1e-12);
}

TEST(PedestrianWorld, InvisibleAgentIsWalkedIntoAndTheHitIsAPedestrians) {
  CrowdWorld world(WithPedestrians(config::PedestrianConfig::ORCA), Laser());
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0})};
  layout.pedestrians = {Pedestrian({3.0, 0.0}, {-3.0, 0.0})};
  world.Reset(layout, 1);
  for (int k = 0; k < 60 && !world.done(); ++k) world.Step({{}});
  EXPECT_EQ(world.agents()[0].status, AgentStatus::kCollided);
  EXPECT_TRUE(world.agents()[0].hit_pedestrian);
  // The pedestrian walks on; the agent has left the world.
  const Vec2 at = world.pedestrians()[0].position;
  world.Step({{}});
  EXPECT_LT(world.pedestrians()[0].position.x, at.x);
}

class PedestrianKinds : public ::testing::TestWithParam<config::PedestrianConfig::Kind> {};

TEST_P(PedestrianKinds, VisibleStandingAgentIsAvoided) {
  CrowdWorld world(WithPedestrians(GetParam(), /*visible=*/true), Laser());
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0})};
  layout.pedestrians = {Pedestrian({3.0, 0.2}, {-3.0, 0.2})};
  world.Reset(layout, 1);
  double closest = world.MinSeparation(0);
  for (int k = 0; k < 120; ++k) {
    world.Step({{}});
    closest = std::min(closest, world.MinSeparation(0));
  }
  EXPECT_EQ(world.agents()[0].status, AgentStatus::kRunning);
  EXPECT_GT(closest, 0.0);
  EXPECT_LT(world.pedestrians()[0].position.x, -2.0);  // and it got past
}

TEST_P(PedestrianKinds, WalkAroundABoxToTheGoalAndStandThereWithinTheSpeedCap) {
  CrowdWorld world(WithPedestrians(GetParam()), Laser());
  ScenarioLayout layout = Open();
  Obstacle box;
  box.pose = {0.0, 0.1, 0.3};
  box.half_x = 0.5;
  box.half_y = 0.5;
  layout.obstacles = {box};
  layout.agents = {Agent({-5.0, -5.0, 0.0}, {-5.0, -4.0})};
  layout.pedestrians = {Pedestrian({-3.0, 0.0}, {3.0, 0.0}, 0.3, 0.8)};
  world.Reset(layout, 1);
  const double cap = GetParam() == config::PedestrianConfig::ORCA ? 0.8 : 1.3 * 0.8;
  for (int k = 0; k < 200; ++k) {
    world.Step({{}});
    const PedestrianState& p = world.pedestrians()[0];
    // ORCA keeps the body out; social force only pushes it back, so its centre stays out.
    const double kept = GetParam() == config::PedestrianConfig::ORCA ? p.radius - 1e-6 : 0.0;
    ASSERT_GT(DistanceToObstacle(box, p.position), kept) << "step " << k;
    ASSERT_LE(std::hypot(p.velocity.x, p.velocity.y), cap + 1e-9) << "step " << k;
  }
  const PedestrianState& p = world.pedestrians()[0];
  EXPECT_LT(Distance(p.position, p.goal), 0.1);
  EXPECT_LT(std::hypot(p.velocity.x, p.velocity.y), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Kinds, PedestrianKinds,
                         ::testing::Values(config::PedestrianConfig::ORCA,
                                           config::PedestrianConfig::SOCIAL_FORCE),
                         [](const auto& info) {
                           return info.param == config::PedestrianConfig::ORCA ? "Orca"
                                                                               : "SocialForce";
                         });

TEST(PedestrianWorld, WallsAndObstaclesAreThePedestriansToo) {
  ScenarioLayout layout = Open(6.0);
  Obstacle disc;
  disc.shape = ObstacleShape::kCylinder;
  disc.pose = {1.0, 1.0, 0.0};
  disc.radius = 0.4;
  layout.obstacles = {disc};
  const PedestrianObstacles obstacles = PedestrianObstaclesOf(layout);
  ASSERT_EQ(obstacles.circles.size(), 1u);
  EXPECT_DOUBLE_EQ(obstacles.circles[0].radius, 0.4);
  ASSERT_EQ(obstacles.polygons.size(), 1u);  // the arena's boundary
  EXPECT_NEAR(ObstacleDistance(obstacles, {2.5, 0.0}), 0.5, 1e-12);
  layout.walls = false;
  EXPECT_TRUE(PedestrianObstaclesOf(layout).polygons.empty());
}

TEST(PedestrianWorld, BadSettingsAreRejectedByName) {
  config::PedestrianConfig cfg;
  cfg.mutable_orca()->set_time_horizon_s(0.0);
  try {
    PedestrianCrowd crowd(cfg);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("time_horizon_s"));
  }
  config::Config inverted;
  inverted.mutable_sim()->mutable_pedestrians()->set_radius_min_m(0.5);
  inverted.mutable_sim()->mutable_pedestrians()->set_radius_max_m(0.3);
  try {
    MakeScenarioGenerator(config::TOWARDS, inverted);
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("sim.pedestrians.radius_min_m"));
  }
}

TEST(PedestrianWorld, LayoutChecksNameThePedestrian) {
  ScenarioLayout layout = Open(10.0);
  layout.agents = {Agent({-3.0, 0.0, 0.0}, {3.0, 0.0})};
  layout.pedestrians = {Pedestrian({-3.0, 0.5}, {0.0, 3.0})};  // 0.5 m < 0.25 + 0.3 + 0.2
  EXPECT_THAT(ValidateLayout(layout, 0.2), HasSubstr("starts of agent 0 and pedestrian 0"));
  layout.pedestrians[0].start = {0.0, 4.7};
  EXPECT_THAT(ValidateLayout(layout, 0.2), HasSubstr("pedestrian 0's start"));
}

}  // namespace
}  // namespace socnav::sim
