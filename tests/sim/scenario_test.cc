#include "sim/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace socnav::sim {
namespace {

using ::testing::HasSubstr;

const config::ScenarioKind kKinds[] = {config::RANDOM, config::PASSING, config::TOWARDS,
                                       config::CROSSING};
const unsigned kAgentCounts[] = {1, 2, 4, 7};
constexpr int kSeeds = 200;

config::Config ConfigWithAgents(unsigned n) {
  config::Config cfg;
  cfg.mutable_sim()->set_num_agents(n);
  return cfg;
}

ScenarioLayout Draw(config::ScenarioKind kind, const config::Config& cfg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  return MakeScenarioGenerator(kind, cfg)->Generate(rng);
}

Vec2 StartOf(const AgentSpawn& a) { return {a.start.x, a.start.y}; }

// Unit vector from a's start to its goal.
Vec2 Direction(const AgentSpawn& a) {
  const double d = Distance(StartOf(a), a.goal);
  return {(a.goal.x - a.start.x) / d, (a.goal.y - a.start.y) / d};
}

double Dot(const Vec2& a, const Vec2& b) { return a.x * b.x + a.y * b.y; }

// Component of (p - q) perpendicular to the unit direction u.
double Lateral(const Vec2& p, const Vec2& q, const Vec2& u) {
  return -(p.x - q.x) * u.y + (p.y - q.y) * u.x;
}

// The checks of ValidateLayout, redone here from DistanceToObstacle and the arena bounds.
void ExpectValidIndependently(const ScenarioLayout& l, double clearance) {
  for (std::size_t i = 0; i < l.agents.size(); ++i) {
    const AgentSpawn& a = l.agents[i];
    for (const Vec2& p : {StartOf(a), a.goal}) {
      EXPECT_LE(std::abs(p.x) + a.radius + clearance, l.width / 2.0 + 1e-9);
      EXPECT_LE(std::abs(p.y) + a.radius + clearance, l.height / 2.0 + 1e-9);
      for (const Obstacle& o : l.obstacles) {
        EXPECT_GE(DistanceToObstacle(o, p), a.radius + clearance - 1e-9);
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      const AgentSpawn& b = l.agents[j];
      EXPECT_GE(Distance(StartOf(a), StartOf(b)), a.radius + b.radius + clearance - 1e-9);
      EXPECT_GE(Distance(a.goal, b.goal), a.radius + b.radius + clearance - 1e-9);
    }
  }
}

TEST(Scenario, NamesAreLowerCase) {
  EXPECT_EQ(ScenarioName(config::RANDOM), "random");
  EXPECT_EQ(ScenarioName(config::PASSING), "passing");
  EXPECT_EQ(ScenarioName(config::TOWARDS), "towards");
  EXPECT_EQ(ScenarioName(config::CROSSING), "crossing");
  EXPECT_EQ(MakeScenarioGenerator(config::CROSSING, config::Config())->name(), "crossing");
}

TEST(Scenario, EveryKindAndCountGivesValidLayouts) {
  for (const auto kind : kKinds) {
    for (const unsigned n : kAgentCounts) {
      const config::Config cfg = ConfigWithAgents(n);
      const auto gen = MakeScenarioGenerator(kind, cfg);
      const double clearance = cfg.scenario().clearance_m();
      for (int seed = 0; seed < kSeeds; ++seed) {
        SCOPED_TRACE(ScenarioName(kind) + " agents=" + std::to_string(n) +
                     " seed=" + std::to_string(seed));
        std::mt19937_64 rng(seed);
        const ScenarioLayout l = gen->Generate(rng);
        ASSERT_EQ(l.agents.size(), n);
        ASSERT_EQ(l.obstacles.size(), cfg.sim().num_obstacles());
        EXPECT_EQ(l.kind, kind);
        EXPECT_EQ(l.width, cfg.sim().arena_width_m());
        EXPECT_EQ(l.height, cfg.sim().arena_height_m());
        EXPECT_EQ(ValidateLayout(l, clearance), "");
        ExpectValidIndependently(l, clearance);
        for (const AgentSpawn& a : l.agents) {
          EXPECT_GE(a.radius, cfg.sim().agent_radius_min_m());
          EXPECT_LE(a.radius, cfg.sim().agent_radius_max_m());
          // Facing the goal within the heading jitter.
          const double to_goal = std::atan2(a.goal.y - a.start.y, a.goal.x - a.start.x);
          EXPECT_LE(std::abs(WrapAngle(a.start.yaw - to_goal)), 20.0 * M_PI / 180.0 + 1e-9);
        }
        for (const Obstacle& o : l.obstacles) {
          EXPECT_LE(std::abs(o.pose.x), l.width / 2.0);
          EXPECT_LE(std::abs(o.pose.y), l.height / 2.0);
          if (o.shape == ObstacleShape::kBox) {
            EXPECT_GE(2.0 * o.half_x, 0.2);
            EXPECT_LE(2.0 * o.half_x, 0.8);
            EXPECT_GE(2.0 * o.half_y, 0.2);
            EXPECT_LE(2.0 * o.half_y, 0.8);
          } else {
            EXPECT_GE(2.0 * o.radius, 0.2);
            EXPECT_LE(2.0 * o.radius, 0.8);
          }
        }
      }
    }
  }
}

TEST(Scenario, ObstaclesVaryInShapeAndSize) {
  int boxes = 0;
  int cylinders = 0;
  double smallest = 1e9;
  double largest = 0.0;
  for (int seed = 0; seed < 20; ++seed) {
    for (const Obstacle& o : Draw(config::RANDOM, config::Config(), seed).obstacles) {
      const double size = o.shape == ObstacleShape::kBox ? 2.0 * o.half_x : 2.0 * o.radius;
      (o.shape == ObstacleShape::kBox ? boxes : cylinders)++;
      smallest = std::min(smallest, size);
      largest = std::max(largest, size);
    }
  }
  EXPECT_GT(boxes, 50);
  EXPECT_GT(cylinders, 50);
  EXPECT_LT(smallest, 0.3);
  EXPECT_GT(largest, 0.7);
}

void ExpectSameLayout(const ScenarioLayout& a, const ScenarioLayout& b) {
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.walls, b.walls);
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t k = 0; k < a.obstacles.size(); ++k) {
    const Obstacle& p = a.obstacles[k];
    const Obstacle& q = b.obstacles[k];
    EXPECT_EQ(p.shape, q.shape);
    EXPECT_EQ(p.pose.x, q.pose.x);
    EXPECT_EQ(p.pose.y, q.pose.y);
    EXPECT_EQ(p.pose.yaw, q.pose.yaw);
    EXPECT_EQ(p.half_x, q.half_x);
    EXPECT_EQ(p.half_y, q.half_y);
    EXPECT_EQ(p.radius, q.radius);
  }
  ASSERT_EQ(a.agents.size(), b.agents.size());
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    const AgentSpawn& p = a.agents[i];
    const AgentSpawn& q = b.agents[i];
    EXPECT_EQ(p.start.x, q.start.x);
    EXPECT_EQ(p.start.y, q.start.y);
    EXPECT_EQ(p.start.yaw, q.start.yaw);
    EXPECT_EQ(p.goal.x, q.goal.x);
    EXPECT_EQ(p.goal.y, q.goal.y);
    EXPECT_EQ(p.radius, q.radius);
  }
}

TEST(Scenario, SameSeedSameLayoutOtherSeedOtherLayout) {
  for (const auto kind : kKinds) {
    SCOPED_TRACE(ScenarioName(kind));
    const config::Config cfg;
    for (int seed = 0; seed < 20; ++seed) {
      const ScenarioLayout a = Draw(kind, cfg, seed);
      ExpectSameLayout(a, Draw(kind, cfg, seed));
      const ScenarioLayout b = Draw(kind, cfg, seed + 1000);
      EXPECT_NE(a.agents[0].start.x, b.agents[0].start.x);
      EXPECT_NE(a.obstacles[0].pose.x, b.obstacles[0].pose.x);
    }
  }
}

TEST(Scenario, TowardsPairsMeetHeadOnOnOneLine) {
  const config::Config cfg = ConfigWithAgents(4);
  const double jitter = cfg.scenario().jitter_m();
  for (int seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const ScenarioLayout l = Draw(config::TOWARDS, cfg, seed);
    for (std::size_t i = 0; i + 1 < l.agents.size(); i += 2) {
      const AgentSpawn& a = l.agents[i];
      const AgentSpawn& b = l.agents[i + 1];
      // Each goal lies where the opposite agent starts (up to both jitters).
      EXPECT_LE(Distance(a.goal, StartOf(b)), 2.0 * jitter + 1e-9);
      EXPECT_LE(Distance(b.goal, StartOf(a)), 2.0 * jitter + 1e-9);
      // Opposite directions, and b's start lies on a's line.
      EXPECT_LT(Dot(Direction(a), Direction(b)), -0.98);
      EXPECT_LE(std::abs(Lateral(StartOf(b), StartOf(a), Direction(a))), 2.0 * jitter + 1e-9);
      EXPECT_NEAR(Distance(StartOf(a), a.goal), cfg.scenario().route_length_m(),
                  2.0 * jitter + 1e-9);
    }
  }
}

TEST(Scenario, PassingLanesAreOppositeAndOffset) {
  config::Config cfg = ConfigWithAgents(2);
  cfg.mutable_scenario()->set_jitter_m(0.0);
  cfg.mutable_scenario()->set_heading_jitter_deg(0.0);
  cfg.mutable_scenario()->set_lane_offset_m(1.0);
  for (int seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(seed);
    const ScenarioLayout l = Draw(config::PASSING, cfg, seed);
    const AgentSpawn& a = l.agents[0];
    const AgentSpawn& b = l.agents[1];
    EXPECT_NEAR(Dot(Direction(a), Direction(b)), -1.0, 1e-9);
    EXPECT_NEAR(std::abs(Lateral(StartOf(b), StartOf(a), Direction(a))), 1.0, 1e-9);
    EXPECT_NEAR(std::abs(Lateral(b.goal, StartOf(a), Direction(a))), 1.0, 1e-9);
    EXPECT_NEAR(Distance(StartOf(a), a.goal), 8.0, 1e-9);
    // The two agents pass each other: b starts at the far end of a's route.
    EXPECT_GT(Dot({b.start.x - a.start.x, b.start.y - a.start.y}, Direction(a)), 7.9);
    EXPECT_NEAR(WrapAngle(a.start.yaw - std::atan2(Direction(a).y, Direction(a).x)), 0.0, 1e-9);
  }
  // With the default jitter the offset holds up to the jitter.
  cfg = ConfigWithAgents(4);
  for (int seed = 0; seed < kSeeds; ++seed) {
    const ScenarioLayout l = Draw(config::PASSING, cfg, seed);
    for (std::size_t i = 0; i < 4; i += 2) {
      const AgentSpawn& a = l.agents[i];
      const AgentSpawn& b = l.agents[i + 1];
      EXPECT_LT(Dot(Direction(a), Direction(b)), -0.98);
      EXPECT_NEAR(std::abs(Lateral(StartOf(b), StartOf(a), Direction(a))), 0.6, 0.6 + 1e-9);
    }
  }
}

TEST(Scenario, CrossingFlowsArePerpendicularAndMeetMidArena) {
  for (const unsigned n : {2u, 4u, 7u}) {
    const config::Config cfg = ConfigWithAgents(n);
    for (int seed = 0; seed < kSeeds; ++seed) {
      SCOPED_TRACE(std::to_string(n) + " agents, seed " + std::to_string(seed));
      const ScenarioLayout l = Draw(config::CROSSING, cfg, seed);
      for (std::size_t i = 0; i < n; ++i) {
        const AgentSpawn& a = l.agents[i];
        for (std::size_t j = i + 1; j < n; ++j) {
          const double c = Dot(Direction(a), Direction(l.agents[j]));
          if ((i + j) % 2 == 0) {
            EXPECT_GT(c, 0.98);  // same flow: parallel, same way
          } else {
            EXPECT_LT(std::abs(c), 0.2);  // other flow: perpendicular
          }
        }
        // Every route passes near the centre halfway along.
        const Vec2 mid{(a.start.x + a.goal.x) / 2.0, (a.start.y + a.goal.y) / 2.0};
        EXPECT_LT(std::hypot(mid.x, mid.y), 3.0);
      }
    }
  }
}

TEST(Scenario, RandomRoutesHaveTheConfiguredLength) {
  const config::Config cfg;
  for (int seed = 0; seed < kSeeds; ++seed) {
    for (const AgentSpawn& a : Draw(config::RANDOM, cfg, seed).agents) {
      EXPECT_NEAR(Distance(StartOf(a), a.goal), 8.0, 0.3 + 1e-9);
    }
  }
}

TEST(Scenario, RouteLengthIsClampedToTheArena) {
  config::Config cfg;
  cfg.mutable_scenario()->set_route_length_m(100.0);
  for (const auto kind : kKinds) {
    SCOPED_TRACE(ScenarioName(kind));
    for (int seed = 0; seed < 20; ++seed) {
      const ScenarioLayout l = Draw(kind, cfg, seed);
      EXPECT_EQ(ValidateLayout(l, cfg.scenario().clearance_m()), "");
      for (const AgentSpawn& a : l.agents) EXPECT_GT(Distance(StartOf(a), a.goal), 8.0);
    }
  }
}

TEST(Scenario, ImpossibleConfigsThrowWithAMessage) {
  // Obstacles wider than the arena cannot stay clear of the starts and goals.
  config::Config cfg = ConfigWithAgents(1);
  cfg.mutable_sim()->set_arena_width_m(4.0);
  cfg.mutable_sim()->set_arena_height_m(4.0);
  cfg.mutable_sim()->set_num_obstacles(1000);
  cfg.mutable_sim()->set_obstacle_size_min_m(12.0);
  cfg.mutable_sim()->set_obstacle_size_max_m(14.0);
  for (const auto kind : kKinds) {
    SCOPED_TRACE(ScenarioName(kind));
    try {
      Draw(kind, cfg, 1);
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), HasSubstr("obstacle"));
      EXPECT_THAT(e.what(), HasSubstr("sim.num_obstacles"));
    }
  }
  config::Config crowded = ConfigWithAgents(256);
  for (const auto kind : kKinds) {
    SCOPED_TRACE(ScenarioName(kind));
    try {
      Draw(kind, crowded, 1);
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), HasSubstr("sim.num_agents"));
    }
  }
  config::Config inverted;
  inverted.mutable_sim()->set_agent_radius_min_m(0.5);
  inverted.mutable_sim()->set_agent_radius_max_m(0.3);
  EXPECT_THROW(MakeScenarioGenerator(config::RANDOM, inverted), std::runtime_error);
}

TEST(Scenario, DistanceToCylinder) {
  Obstacle c;
  c.shape = ObstacleShape::kCylinder;
  c.pose = {1.0, 2.0, 0.7};
  c.radius = 0.5;
  EXPECT_NEAR(DistanceToObstacle(c, {4.0, 6.0}), 4.5, 1e-12);
  EXPECT_NEAR(DistanceToObstacle(c, {1.0, 2.0}), -0.5, 1e-12);
  EXPECT_NEAR(DistanceToObstacle(c, {1.3, 2.0}), -0.2, 1e-12);
  EXPECT_NEAR(DistanceToObstacle(c, {1.0, 2.5}), 0.0, 1e-12);
}

TEST(Scenario, DistanceToAxisAlignedBox) {
  Obstacle b;
  b.pose = {0.0, 0.0, 0.0};
  b.half_x = 1.0;
  b.half_y = 0.5;
  EXPECT_NEAR(DistanceToObstacle(b, {3.0, 0.0}), 2.0, 1e-12);   // beside a face
  EXPECT_NEAR(DistanceToObstacle(b, {0.2, -1.5}), 1.0, 1e-12);  // below a face
  EXPECT_NEAR(DistanceToObstacle(b, {4.0, 4.5}), 5.0, 1e-12);   // off a corner: 3-4-5
  EXPECT_NEAR(DistanceToObstacle(b, {0.0, 0.0}), -0.5, 1e-12);  // centre: nearest face
  EXPECT_NEAR(DistanceToObstacle(b, {0.8, 0.1}), -0.2, 1e-12);  // inside, nearer the x face
  EXPECT_NEAR(DistanceToObstacle(b, {1.0, 0.5}), 0.0, 1e-12);   // on a corner
}

TEST(Scenario, DistanceToRotatedBox) {
  Obstacle b;
  b.pose = {2.0, 1.0, M_PI / 4};
  b.half_x = 1.0;
  b.half_y = 1.0;
  const double s = std::sqrt(2.0);
  // The box's corners lie sqrt(2) from its centre along the world axes.
  EXPECT_NEAR(DistanceToObstacle(b, {2.0 + s, 1.0}), 0.0, 1e-12);
  EXPECT_NEAR(DistanceToObstacle(b, {2.0, 1.0 - s}), 0.0, 1e-12);
  // Beyond a corner along the diagonal the distance is to the corner.
  EXPECT_NEAR(DistanceToObstacle(b, {2.0 + s + 1.5, 1.0}), 1.5, 1e-12);
  // Along the box's own x axis, 3 from the centre: 2 from the face.
  EXPECT_NEAR(DistanceToObstacle(b, {2.0 + 3.0 / s, 1.0 + 3.0 / s}), 2.0, 1e-12);
  EXPECT_NEAR(DistanceToObstacle(b, {2.0, 1.0}), -1.0, 1e-12);
  // An axis-aligned point 1.2 right of the centre is inside (corners reach 1.414).
  EXPECT_LT(DistanceToObstacle(b, {3.2, 1.0}), 0.0);
  EXPECT_NEAR(DistanceToObstacle(b, {3.2, 1.0}), 1.2 / s - 1.0, 1e-12);
}

TEST(Scenario, ValidateLayoutNamesTheViolation) {
  ScenarioLayout l;
  l.width = 10.0;
  l.height = 10.0;
  AgentSpawn a;
  a.start = {-3.0, 0.0, 0.0};
  a.goal = {3.0, 0.0};
  a.radius = 0.25;
  l.agents = {a};
  EXPECT_EQ(ValidateLayout(l, 0.2), "");

  ScenarioLayout edge = l;
  edge.agents[0].goal = {4.7, 0.0};  // 0.3 m from the edge < 0.45
  EXPECT_THAT(ValidateLayout(edge, 0.2), HasSubstr("arena edge"));

  ScenarioLayout blocked = l;
  Obstacle o;
  o.shape = ObstacleShape::kCylinder;
  o.pose = {3.5, 0.0, 0.0};
  o.radius = 0.2;  // 0.3 m from the goal < 0.45
  blocked.obstacles = {o};
  EXPECT_THAT(ValidateLayout(blocked, 0.2), HasSubstr("obstacle 0"));

  ScenarioLayout overlap = l;
  AgentSpawn b = a;
  b.start = {-3.0, 0.6, 0.0};  // 0.6 m < 0.25 + 0.25 + 0.2
  b.goal = {0.0, 3.0};
  overlap.agents.push_back(b);
  EXPECT_THAT(ValidateLayout(overlap, 0.2), HasSubstr("starts of agents 0 and 1"));
  overlap.agents[1].start = {-3.0, 0.8, 0.0};  // 0.8 m clears 0.7
  EXPECT_EQ(ValidateLayout(overlap, 0.2), "");
  overlap.agents[1].goal = {3.0, -0.5};
  EXPECT_THAT(ValidateLayout(overlap, 0.2), HasSubstr("goals of agents 0 and 1"));
}

}  // namespace
}  // namespace socnav::sim
