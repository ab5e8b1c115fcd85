#pragma once
// Scenario layouts (arena, static obstacles, agents' starts and goals) and their generators.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "sim/geometry.h"

namespace socnav::sim {

enum class ObstacleShape { kBox, kCylinder };

// A static obstacle. Boxes use half_x/half_y along the pose's axes; cylinders use radius.
struct Obstacle {
  ObstacleShape shape = ObstacleShape::kBox;
  Pose2 pose;
  double half_x = 0.0;
  double half_y = 0.0;
  double radius = 0.0;
};

// Where an agent starts (pose), where it must go (goal) and its body radius.
struct AgentSpawn {
  Pose2 start;
  Vec2 goal;
  double radius = 0.25;
};

// Where a pedestrian starts, where it walks to, its body radius and preferred speed (m/s).
struct PedestrianSpawn {
  Vec2 start;
  Vec2 goal;
  double radius = 0.3;
  double preferred_speed = 1.0;
};

// One episode's world: an arena centred on the origin, [-width/2, width/2] x [-height/2, height/2].
struct ScenarioLayout {
  config::ScenarioKind kind = config::RANDOM;
  double width = 12.0;
  double height = 12.0;
  bool walls = true;
  std::vector<Obstacle> obstacles;
  std::vector<AgentSpawn> agents;
  std::vector<PedestrianSpawn> pedestrians;
};

// Draws layouts of one scenario kind; the same rng state gives the same layout.
class ScenarioGenerator {
 public:
  virtual ~ScenarioGenerator() = default;
  // A new valid layout (see ValidateLayout) drawn from `rng`.
  virtual ScenarioLayout Generate(std::mt19937_64& rng) const = 0;
  // The scenario's name as in configs and tables ("passing", ...).
  virtual std::string name() const = 0;
};

// The generator of `kind` configured by cfg.sim and cfg.scenario.
std::unique_ptr<ScenarioGenerator> MakeScenarioGenerator(config::ScenarioKind kind,
                                                         const config::Config& cfg);

// Lower-case name of a scenario kind ("random", "passing", "towards", "crossing").
std::string ScenarioName(config::ScenarioKind kind);

// Empty when every start and goal of the agents and pedestrians lies inside the arena, clear of
// obstacles and walls by `clearance` plus the body's radius, and starts (and goals) do not
// overlap each other; otherwise a sentence naming the first violation.
std::string ValidateLayout(const ScenarioLayout& layout, double clearance);

// Distance from point p to the surface of obstacle o (negative inside).
double DistanceToObstacle(const Obstacle& o, const Vec2& p);

}  // namespace socnav::sim
