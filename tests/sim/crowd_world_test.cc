#include "sim/crowd_world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace socnav::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTolerance = 0.01;  // metres

config::SimConfig Sim(bool merged) {
  config::SimConfig sim;
  sim.set_merge_static_obstacles(merged);
  return sim;
}

config::LaserConfig Laser(unsigned beams, double fov_deg, double range_max) {
  config::LaserConfig laser;
  laser.set_beams(beams);
  laser.set_fov_min_deg(-fov_deg / 2);
  laser.set_fov_max_deg(fov_deg / 2);
  laser.set_range_max_m(range_max);
  return laser;
}

Obstacle Box(double x, double y, double yaw, double hx, double hy) {
  Obstacle o;
  o.shape = ObstacleShape::kBox;
  o.pose = {x, y, yaw};
  o.half_x = hx;
  o.half_y = hy;
  return o;
}

Obstacle Cylinder(double x, double y, double r) {
  Obstacle o;
  o.shape = ObstacleShape::kCylinder;
  o.pose = {x, y, 0.0};
  o.radius = r;
  return o;
}

AgentSpawn Agent(Pose2 start, Vec2 goal = {100.0, 100.0}, double radius = 0.25) {
  return {start, goal, radius};
}

ScenarioLayout Open(double size = 40.0) {
  ScenarioLayout layout;
  layout.width = size;
  layout.height = size;
  layout.walls = false;
  return layout;
}

// Distance along the unit ray (o, d) to a circle, +inf on a miss.
double RayToCircle(Vec2 o, Vec2 d, Vec2 c, double r) {
  const double fx = o.x - c.x, fy = o.y - c.y;
  const double b = fx * d.x + fy * d.y;
  const double disc = b * b - (fx * fx + fy * fy - r * r);
  if (disc < 0.0) return kInf;
  const double t = -b - std::sqrt(disc);
  return t >= 0.0 ? t : kInf;
}

// Distance along the unit ray (o, d) to a box (slab method in the box frame), +inf on a miss.
double RayToBox(Vec2 o, Vec2 d, const Obstacle& box) {
  const Vec2 lo = ToLocal(box.pose, o);
  const double c = std::cos(box.pose.yaw), s = std::sin(box.pose.yaw);
  const double dl[2] = {c * d.x + s * d.y, -s * d.x + c * d.y};
  const double p[2] = {lo.x, lo.y};
  const double h[2] = {box.half_x, box.half_y};
  double t0 = 0.0, t1 = kInf;
  for (int k = 0; k < 2; ++k) {
    if (std::abs(dl[k]) < 1e-12) {
      if (std::abs(p[k]) > h[k]) return kInf;
      continue;
    }
    double a = (-h[k] - p[k]) / dl[k], b = (h[k] - p[k]) / dl[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 ? t0 : kInf;
}

// Distance from inside the arena along the unit ray to its boundary.
double RayToWalls(Vec2 o, Vec2 d, const ScenarioLayout& layout) {
  double t = kInf;
  if (d.x > 1e-12) t = std::min(t, (layout.width / 2 - o.x) / d.x);
  if (d.x < -1e-12) t = std::min(t, (-layout.width / 2 - o.x) / d.x);
  if (d.y > 1e-12) t = std::min(t, (layout.height / 2 - o.y) / d.y);
  if (d.y < -1e-12) t = std::min(t, (-layout.height / 2 - o.y) / d.y);
  return t;
}

// What agent i's laser should read at `beam_angle`, with the static obstacles grown by `grow`
// metres (shrunk when negative).
double ExpectedRange(const CrowdWorld& world, std::size_t i, double beam_angle,
                     const config::LaserConfig& laser, double grow = 0.0) {
  const AgentState& self = world.agents()[i];
  const Vec2 o{self.pose.x, self.pose.y};
  const Vec2 d{std::cos(self.pose.yaw + beam_angle), std::sin(self.pose.yaw + beam_angle)};
  double t = world.layout().walls ? RayToWalls(o, d, world.layout()) : kInf;
  for (Obstacle ob : world.layout().obstacles) {
    ob.half_x += grow;
    ob.half_y += grow;
    ob.radius += grow;
    t = std::min(t, ob.shape == ObstacleShape::kBox
                        ? RayToBox(o, d, ob)
                        : RayToCircle(o, d, {ob.pose.x, ob.pose.y}, ob.radius));
  }
  for (std::size_t j = 0; j < world.agents().size(); ++j) {
    const AgentState& a = world.agents()[j];
    if (j == i || a.status != AgentStatus::kRunning) continue;
    t = std::min(t, RayToCircle(o, d, {a.pose.x, a.pose.y}, a.radius));
  }
  return std::clamp(t, laser.range_min_m(), laser.range_max_m());
}

// Checks every beam of every agent against the analytic geometry: within 1 cm of the exact
// range, and between the ranges for obstacles grown and shrunk by kSurfaceTolerance (which is
// what bounds a ray grazing a meshed cylinder). Returns how many beams had a return.
int ExpectScansMatchGeometry(CrowdWorld& world, const config::LaserConfig& laser) {
  constexpr double kSurfaceTolerance = 0.002;  // metres
  constexpr double kFloat = 1e-4;              // metres
  const std::vector<double> angles = BeamAngles(laser);
  int returns = 0;
  int grazing = 0;
  Scan scan;
  for (std::size_t i = 0; i < world.agents().size(); ++i) {
    world.Scan(i, &scan);
    EXPECT_EQ(scan.size(), angles.size());
    for (std::size_t k = 0; k < scan.size(); ++k) {
      const double exact = ExpectedRange(world, i, angles[k], laser);
      const double lo = ExpectedRange(world, i, angles[k], laser, kSurfaceTolerance);
      const double hi = ExpectedRange(world, i, angles[k], laser, -kSurfaceTolerance);
      EXPECT_GE(scan[k], lo - kFloat) << "agent " << i << " beam " << k;
      EXPECT_LE(scan[k], hi + kFloat) << "agent " << i << " beam " << k;
      if (hi - lo < kTolerance) {
        EXPECT_NEAR(scan[k], exact, kTolerance) << "agent " << i << " beam " << k;
      } else {
        ++grazing;
      }
      if (exact < laser.range_max_m()) ++returns;
    }
  }
  EXPECT_LE(grazing, 0.05 * world.agents().size() * angles.size());
  return returns;
}

class CrowdWorldLaser : public ::testing::TestWithParam<bool> {};

TEST_P(CrowdWorldLaser, WallsAtAnalyticDistances) {
  const auto laser = Laser(360, 360.0, 20.0);
  CrowdWorld world(Sim(GetParam()), laser);
  ScenarioLayout layout;
  layout.width = 10.0;
  layout.height = 8.0;
  for (const double yaw : {0.0, 0.7, -2.0, M_PI}) {
    layout.agents = {Agent({1.0, -0.5, yaw}), Agent({-3.9, 3.2, -yaw})};
    world.Reset(layout, 1);
    EXPECT_EQ(ExpectScansMatchGeometry(world, laser), 2 * 360);
  }
}

TEST_P(CrowdWorldLaser, BoxesAndCylindersAtAnalyticDistances) {
  const auto laser = Laser(720, 360.0, 6.0);
  CrowdWorld world(Sim(GetParam()), laser);
  ScenarioLayout layout = Open();
  layout.obstacles = {Box(3.0, 1.0, 0.4, 0.5, 0.3), Box(-1.0, -2.5, -1.1, 0.8, 0.2),
                      Cylinder(-2.0, 2.0, 0.45), Cylinder(0.0, 3.5, 0.8), Cylinder(1.5, -1.5, 0.1)};
  for (const double yaw : {0.0, 1.3, -2.7}) {
    layout.agents = {Agent({0.0, 0.0, yaw}), Agent({1.2, 1.4, yaw + 0.5}, {}, 0.3)};
    world.Reset(layout, 1);
    EXPECT_GT(ExpectScansMatchGeometry(world, laser), 400);
  }
}

TEST_P(CrowdWorldLaser, CastingAgentIsNeverHit) {
  const auto laser = Laser(360, 360.0, 4.0);
  CrowdWorld world(Sim(GetParam()), laser);
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.3, -0.2, 0.9}, {}, 1.0)};
  world.Reset(layout, 1);
  Scan scan;
  world.Scan(0, &scan);
  for (const float r : scan) EXPECT_EQ(r, 4.0f);
}

TEST_P(CrowdWorldLaser, OtherAgentSeenAtItsSurface) {
  const auto laser = Laser(181, 180.0, 4.0);  // beam 90 points straight ahead
  CrowdWorld world(Sim(GetParam()), laser);
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0}), Agent({2.0, 0.0, M_PI}, {}, 0.3)};
  world.Reset(layout, 1);
  Scan scan;
  world.Scan(0, &scan);
  EXPECT_NEAR(scan[90], 1.7, 1e-4);
  world.Scan(1, &scan);
  EXPECT_NEAR(scan[90], 1.75, 1e-4);
  EXPECT_GT(ExpectScansMatchGeometry(world, laser), 10);
}

TEST_P(CrowdWorldLaser, FinishedAgentsVanish) {
  const auto laser = Laser(181, 180.0, 4.0);
  CrowdWorld world(Sim(GetParam()), laser);
  ScenarioLayout layout = Open();
  // Agent 1 starts on its goal, so it arrives on the first step.
  layout.agents = {Agent({0.0, 0.0, 0.0}), Agent({2.0, 0.0, 0.0}, {2.0, 0.0})};
  world.Reset(layout, 1);
  Scan scan;
  world.Scan(0, &scan);
  EXPECT_LT(scan[90], 2.0f);
  world.Step({{}, {}});
  ASSERT_EQ(world.agents()[1].status, AgentStatus::kArrived);
  world.Scan(0, &scan);
  for (const float r : scan) EXPECT_EQ(r, 4.0f);
  EXPECT_EQ(world.NearestDynamicDistance(0), kInf);
  EXPECT_EQ(world.MinSeparation(0), kInf);
}

TEST_P(CrowdWorldLaser, RandomLayoutsMatchGeometry) {
  const auto laser = Laser(360, 180.0, 4.0);
  CrowdWorld world(Sim(GetParam()), laser);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int round = 0; round < 5; ++round) {
    ScenarioLayout layout;
    for (int k = 0; k < 10; ++k) {
      const double x = 5.0 * u(rng), y = 5.0 * u(rng), size = 0.5 + 0.3 * u(rng);
      layout.obstacles.push_back(k % 2 ? Cylinder(x, y, size / 2)
                                       : Box(x, y, M_PI * u(rng), size / 2, size / 3));
    }
    while (layout.agents.size() < 4) {
      const Vec2 p{5.0 * u(rng), 5.0 * u(rng)};
      const bool clear =
          std::none_of(layout.obstacles.begin(), layout.obstacles.end(), [&](const Obstacle& o) {
            return Distance(p, {o.pose.x, o.pose.y}) < 0.8 + 0.25;
          });
      if (clear) layout.agents.push_back(Agent({p.x, p.y, 4.0 * u(rng)}));
    }
    world.Reset(layout, 1);
    EXPECT_GT(ExpectScansMatchGeometry(world, laser), 100);
  }
}

INSTANTIATE_TEST_SUITE_P(MergeSettings, CrowdWorldLaser, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "Merged" : "Separate"; });

TEST(CrowdWorld, ObstacleCollisionStopsAgent) {
  CrowdWorld world(Sim(true), Laser(360, 180.0, 4.0));
  ScenarioLayout layout = Open();
  layout.obstacles = {Box(0.6, 0.0, 0.0, 0.3, 0.3)};  // 5 cm ahead of the agent's surface
  layout.agents = {Agent({0.0, 0.0, 0.0})};
  world.Reset(layout, 1);
  for (int k = 0; k < 50 && !world.done(); ++k) world.Step({{1.0, 0.0}});
  const AgentState& a = world.agents()[0];
  EXPECT_EQ(a.status, AgentStatus::kCollided);
  EXPECT_GE(a.pose.x, 0.05 - 1e-9);
  EXPECT_LT(a.pose.x, 0.1);
  EXPECT_EQ(a.velocity.v, 0.0);
  const Pose2 stopped = a.pose;
  world.Step({{1.0, 0.0}});
  EXPECT_EQ(world.agents()[0].pose.x, stopped.x);
}

TEST(CrowdWorld, CylinderAndWallCollisions) {
  CrowdWorld world(Sim(false), Laser(360, 180.0, 4.0));
  ScenarioLayout layout;
  layout.width = 6.0;
  layout.height = 6.0;
  layout.obstacles = {Cylinder(-1.0, 0.0, 0.4)};
  layout.agents = {Agent({-1.0, 0.7, -M_PI / 2}), Agent({2.6, 0.0, 0.0}), Agent({0.0, -2.0, 0.0})};
  world.Reset(layout, 1);
  for (int k = 0; k < 50 && world.agents()[1].status == AgentStatus::kRunning; ++k) {
    world.Step({{1.0, 0.0}, {1.0, 0.0}, {}});
  }
  EXPECT_EQ(world.agents()[0].status, AgentStatus::kCollided);
  EXPECT_EQ(world.agents()[1].status, AgentStatus::kCollided);
  EXPECT_GE(world.agents()[1].pose.x, 3.0 - 0.25);
  EXPECT_EQ(world.agents()[2].status, AgentStatus::kRunning);
}

TEST(CrowdWorld, AgentsCollideWithEachOther) {
  CrowdWorld world(Sim(true), Laser(360, 180.0, 4.0));
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0}), Agent({0.6, 0.0, M_PI}), Agent({0.0, 3.0, 0.0})};
  world.Reset(layout, 1);
  EXPECT_NEAR(world.MinSeparation(0), 0.1, 1e-12);
  for (int k = 0; k < 50 && world.agents()[0].status == AgentStatus::kRunning; ++k) {
    world.Step({{1.0, 0.0}, {1.0, 0.0}, {}});
  }
  EXPECT_EQ(world.agents()[0].status, AgentStatus::kCollided);
  EXPECT_EQ(world.agents()[1].status, AgentStatus::kCollided);
  EXPECT_EQ(world.agents()[2].status, AgentStatus::kRunning);
  // The collided agents left the world.
  EXPECT_EQ(world.MinSeparation(2), kInf);
}

TEST(CrowdWorld, ArrivalWithinGoalRadius) {
  auto sim = Sim(true);
  sim.set_goal_radius_m(0.5);
  CrowdWorld world(sim, Laser(360, 180.0, 4.0));
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0}, {1.2, 0.0})};
  world.Reset(layout, 1);
  double before = 0.0;
  for (int k = 0; k < 100 && !world.done(); ++k) {
    before = world.agents()[0].pose.x;
    world.Step({{1.0, 0.0}});
  }
  const AgentState& a = world.agents()[0];
  EXPECT_EQ(a.status, AgentStatus::kArrived);
  EXPECT_LT(before, 0.7);
  EXPECT_GE(a.pose.x, 0.7);
  EXPECT_NEAR(a.path_length, a.pose.x, 1e-9);
  EXPECT_EQ(a.velocity.v, 0.0);
}

TEST(CrowdWorld, TimeLimit) {
  auto sim = Sim(true);
  sim.set_time_limit_s(1.0);
  CrowdWorld world(sim, Laser(360, 180.0, 4.0));
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0})};
  world.Reset(layout, 1);
  for (int k = 0; k < 9; ++k) world.Step({{}});
  EXPECT_EQ(world.agents()[0].status, AgentStatus::kRunning);
  world.Step({{}});
  EXPECT_EQ(world.agents()[0].status, AgentStatus::kTimedOut);
  EXPECT_NEAR(world.time_s(), 1.0, 1e-9);
  EXPECT_TRUE(world.done());
}

TEST(CrowdWorld, VelocityLimitsApplied) {
  CrowdWorld world(Sim(true), Laser(360, 180.0, 4.0));
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0})};
  world.Reset(layout, 1);
  world.Step({{5.0, -5.0}});
  EXPECT_DOUBLE_EQ(world.agents()[0].velocity.v, 0.05);
  EXPECT_DOUBLE_EQ(world.agents()[0].velocity.w, -0.1);
  EXPECT_NEAR(world.agents()[0].path_length, 0.005, 1e-12);
  for (int k = 0; k < 30; ++k) world.Step({{5.0, -5.0}});
  EXPECT_DOUBLE_EQ(world.agents()[0].velocity.v, 1.0);
  EXPECT_DOUBLE_EQ(world.agents()[0].velocity.w, -1.5);
  EXPECT_THROW(world.Step({}), std::invalid_argument);
}

TEST(CrowdWorld, DynamicDistancesUseFieldOfViewAndRange) {
  CrowdWorld world(Sim(true), Laser(360, 180.0, 4.0));
  ScenarioLayout layout = Open();
  layout.agents = {Agent({0.0, 0.0, 0.0}), Agent({2.0, 0.5, 0.0}, {}, 0.3), Agent({-0.9, 0.0, 0.0}),
                   Agent({0.0, 4.5, 0.0})};
  world.Reset(layout, 1);
  EXPECT_NEAR(world.NearestDynamicDistance(0), std::hypot(2.0, 0.5) - 0.3, 1e-12);
  EXPECT_NEAR(world.MinSeparation(0), 0.4, 1e-12);
  EXPECT_EQ(world.NearestDynamicDistance(3), kInf);  // all others behind it or too far
}

TEST(CrowdWorld, NoisyScansAreDeterministic) {
  auto laser = Laser(360, 180.0, 4.0);
  laser.set_noise_std_m(0.05);
  ScenarioLayout layout;
  layout.obstacles = {Box(1.5, 0.5, 0.3, 0.4, 0.2), Cylinder(-1.0, 1.5, 0.3)};
  layout.agents = {Agent({0.0, 0.0, 0.2}), Agent({-2.0, -1.0, 1.0})};
  auto run = [&](bool merged, uint64_t seed) {
    CrowdWorld world(Sim(merged), laser);
    world.Reset(layout, seed);
    std::vector<Scan> scans;
    for (int step = 0; step < 5; ++step) {
      world.Step({{0.5, 0.3}, {1.0, -0.2}});
      for (std::size_t i = 0; i < 2; ++i) {
        scans.emplace_back();
        world.Scan(i, &scans.back());
      }
    }
    return scans;
  };
  for (const bool merged : {true, false}) {
    const auto a = run(merged, 42);
    EXPECT_EQ(a, run(merged, 42));
    EXPECT_NE(a, run(merged, 43));
    for (const Scan& scan : a) {
      for (const float r : scan) {
        EXPECT_GE(r, laser.range_min_m());
        EXPECT_LE(r, laser.range_max_m());
      }
    }
  }
}

}  // namespace
}  // namespace socnav::sim
