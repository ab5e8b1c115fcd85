// Scenario generators. Every kind is drawn by rejection sampling from the given rng only, so the
// same rng state gives the same layout on every platform (no std:: distributions, whose output
// differs between standard libraries).
//
// Geometry. L is scenario.route_length_m clamped to fit the arena; s = 2·agent_radius_max_m +
// clearance_m + 2·jitter_m is the lane spacing, wide enough that two agents on neighbouring lanes
// never overlap whatever their jitter. Patterns are laid out in a frame (u, v) centred on the
// arena and then mapped to the world by one of the arena's symmetries (u along x or y, each axis
// mirrored or not) drawn per layout among those that fit. Agent i belongs to flow i % 2 and to
// lane (or pair) i / 2, so any agent count is spread over the two flows.
//   towards:  pair p on the line v = (p − (P−1)/2)·s; the even agent goes from u = −L/2 to +L/2,
//             the odd one the other way, so each goal is where the opposite agent starts.
//   passing:  as towards, but the two agents of a pair keep lanes lane_offset_m apart
//             (v_p ∓ lane_offset_m/2); pairs are s + lane_offset_m apart.
//   crossing: flow 0 goes along +u on lanes v = (k − (m−1)/2)·s, flow 1 along +v on lanes
//             u = (k − (m−1)/2)·s; the two flows are perpendicular and meet at the arena centre.
//   random:   each start is uniform in the arena; its goal lies L away in a uniform direction.
// Starts and goals are jittered uniformly within a disc of radius jitter_m; every agent starts
// facing its goal ± heading_jitter_deg. Static obstacles (box with sides, or cylinder with a
// diameter, uniform in [obstacle_size_min_m, obstacle_size_max_m]; boxes at a uniform yaw) are
// centred anywhere in the arena and kept agent radius + clearance_m away from every start and goal.
// Pedestrians (sim.pedestrians.count) are bodies num_agents, num_agents + 1, ... of the same
// pattern, placed after the agents with the same checks; each draws its radius and preferred
// speed uniformly from sim.pedestrians' ranges and its route as its pattern index says. With no
// pedestrians, every layout and rng draw is what it was before they existed.

#include "sim/scenario.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <utility>

namespace socnav::sim {
namespace {

constexpr int kLayoutAttempts = 50;   // whole layouts drawn before giving up
constexpr int kPlacementTries = 500;  // draws per agent or obstacle within one layout
// Rounding (m) allowed when a clamped route exactly fills the arena.
constexpr double kFitTolerance = 1e-9;

// Uniform in [0, 1) from the top 53 bits of one draw.
double Unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Uniform in [a, b).
double Uniform(std::mt19937_64& rng, double a, double b) { return a + (b - a) * Unit(rng); }

// Uniform in the disc of radius `r` around `c`.
Vec2 JitterInDisc(std::mt19937_64& rng, const Vec2& c, double r) {
  const double rho = r * std::sqrt(Unit(rng));
  const double phi = 2.0 * M_PI * Unit(rng);
  return {c.x + rho * std::cos(phi), c.y + rho * std::sin(phi)};
}

// The settings a generator needs, read once from the config.
struct Params {
  config::ScenarioKind kind = config::RANDOM;
  double width = 0.0;
  double height = 0.0;
  bool walls = true;
  std::size_t num_agents = 0;
  double radius_min = 0.0;
  double radius_max = 0.0;
  std::size_t num_pedestrians = 0;
  double pedestrian_radius_min = 0.0;
  double pedestrian_radius_max = 0.0;
  double pedestrian_speed_min = 0.0;
  double pedestrian_speed_max = 0.0;
  std::size_t num_bodies = 0;    // agents and pedestrians
  double body_radius_max = 0.0;  // of agents and pedestrians: what lanes and margins must fit
  std::size_t num_obstacles = 0;
  double size_min = 0.0;
  double size_max = 0.0;
  double lane_offset = 0.0;
  double route_length = 0.0;
  double jitter = 0.0;
  double heading_jitter = 0.0;  // rad
  double clearance = 0.0;
};

Params ReadParams(config::ScenarioKind kind, const config::Config& cfg) {
  const auto& sim = cfg.sim();
  const auto& sc = cfg.scenario();
  Params p;
  p.kind = kind;
  p.width = sim.arena_width_m();
  p.height = sim.arena_height_m();
  p.walls = sim.walls();
  p.num_agents = sim.num_agents();
  p.radius_min = sim.agent_radius_min_m();
  p.radius_max = sim.agent_radius_max_m();
  p.num_obstacles = sim.num_obstacles();
  p.size_min = sim.obstacle_size_min_m();
  p.size_max = sim.obstacle_size_max_m();
  p.lane_offset = sc.lane_offset_m();
  p.route_length = sc.route_length_m();
  p.jitter = sc.jitter_m();
  p.heading_jitter = sc.heading_jitter_deg() * M_PI / 180.0;
  p.clearance = sc.clearance_m();
  if (p.radius_min > p.radius_max) {
    throw std::runtime_error(fmt::format(
        "sim.agent_radius_min_m ({}) is larger than sim.agent_radius_max_m ({}); swap them",
        p.radius_min, p.radius_max));
  }
  const config::PedestrianConfig& peds = sim.pedestrians();
  p.num_pedestrians = peds.count();
  p.pedestrian_radius_min = peds.radius_min_m();
  p.pedestrian_radius_max = peds.radius_max_m();
  p.pedestrian_speed_min = peds.preferred_speed_min();
  p.pedestrian_speed_max = peds.preferred_speed_max();
  if (p.pedestrian_radius_min > p.pedestrian_radius_max) {
    throw std::runtime_error(fmt::format(
        "sim.pedestrians.radius_min_m ({}) is larger than sim.pedestrians.radius_max_m ({}); "
        "swap them",
        p.pedestrian_radius_min, p.pedestrian_radius_max));
  }
  if (p.pedestrian_speed_min > p.pedestrian_speed_max) {
    throw std::runtime_error(
        fmt::format("sim.pedestrians.preferred_speed_min ({}) is larger than "
                    "sim.pedestrians.preferred_speed_max ({}); swap them",
                    p.pedestrian_speed_min, p.pedestrian_speed_max));
  }
  p.num_bodies = p.num_agents + p.num_pedestrians;
  p.body_radius_max =
      p.num_pedestrians > 0 ? std::max(p.radius_max, p.pedestrian_radius_max) : p.radius_max;
  if (p.size_min > p.size_max) {
    throw std::runtime_error(fmt::format(
        "sim.obstacle_size_min_m ({}) is larger than sim.obstacle_size_max_m ({}); swap them",
        p.size_min, p.size_max));
  }
  return p;
}

// A start, a goal and a radius: an agent or a pedestrian, as placement checks see it.
struct Body {
  bool pedestrian = false;
  std::size_t index = 0;  // among the agents, or among the pedestrians
  Vec2 start;
  Vec2 goal;
  double radius = 0.0;
};

// The layout's agents, then its pedestrians.
std::vector<Body> Bodies(const ScenarioLayout& layout) {
  std::vector<Body> bodies;
  for (std::size_t i = 0; i < layout.agents.size(); ++i) {
    const AgentSpawn& a = layout.agents[i];
    bodies.push_back({false, i, {a.start.x, a.start.y}, a.goal, a.radius});
  }
  for (std::size_t i = 0; i < layout.pedestrians.size(); ++i) {
    const PedestrianSpawn& p = layout.pedestrians[i];
    bodies.push_back({true, i, p.start, p.goal, p.radius});
  }
  return bodies;
}

// "agent 3", "pedestrian 0".
std::string Name(const Body& b) {
  return fmt::format("{} {}", b.pedestrian ? "pedestrian" : "agent", b.index);
}

// "agents 0 and 1", "pedestrians 0 and 2", "agent 1 and pedestrian 0".
std::string PairName(const Body& a, const Body& b) {
  if (a.pedestrian == b.pedestrian) {
    return fmt::format("{}s {} and {}", a.pedestrian ? "pedestrian" : "agent", a.index, b.index);
  }
  return Name(a) + " and " + Name(b);
}

// Empty when body `i` of `bodies` (of `layout`) has its start and goal inside the arena and clear
// of the obstacles by radius + clearance, and does not overlap the starts (goals) of bodies
// 0..i-1.
std::string BodyViolation(const ScenarioLayout& layout, const std::vector<Body>& bodies,
                          std::size_t i, double clearance) {
  const Body& a = bodies[i];
  const std::string name = Name(a);
  const double keep = a.radius + clearance;
  const std::array<std::pair<const char*, Vec2>, 2> points = {
      {{"start", a.start}, {"goal", a.goal}}};
  for (const auto& [what, p] : points) {
    const double edge =
        std::min(layout.width / 2.0 - std::abs(p.x), layout.height / 2.0 - std::abs(p.y));
    if (edge < 0.0) {
      return fmt::format("{}'s {} ({:.2f}, {:.2f}) lies outside the arena", name, what, p.x, p.y);
    }
    if (edge < keep) {
      return fmt::format(
          "{}'s {} ({:.2f}, {:.2f}) is {:.2f} m inside the arena edge, less "
          "than radius + clearance = {:.2f} m",
          name, what, p.x, p.y, edge, keep);
    }
    for (std::size_t k = 0; k < layout.obstacles.size(); ++k) {
      const double d = DistanceToObstacle(layout.obstacles[k], p);
      if (d < keep) {
        return fmt::format(
            "{}'s {} ({:.2f}, {:.2f}) is {:.2f} m from obstacle {}, less "
            "than radius + clearance = {:.2f} m",
            name, what, p.x, p.y, d, k, keep);
      }
    }
  }
  for (std::size_t j = 0; j < i; ++j) {
    const Body& b = bodies[j];
    const double need = a.radius + b.radius + clearance;
    const double ds = Distance(a.start, b.start);
    if (ds < need) {
      return fmt::format(
          "the starts of {} are {:.2f} m apart, less than the two "
          "radii + clearance = {:.2f} m",
          PairName(b, a), ds, need);
    }
    const double dg = Distance(a.goal, b.goal);
    if (dg < need) {
      return fmt::format(
          "the goals of {} are {:.2f} m apart, less than the two "
          "radii + clearance = {:.2f} m",
          PairName(b, a), dg, need);
    }
  }
  return {};
}

// "4 agents", or "4 agents and 5 pedestrians".
std::string Crowd(const Params& p) {
  if (p.num_pedestrians == 0) return fmt::format("{} agents", p.num_agents);
  return fmt::format("{} agents and {} pedestrians", p.num_agents, p.num_pedestrians);
}

// A start/goal pair in the pattern frame, before jitter.
struct Route {
  Vec2 start;
  Vec2 goal;
};

// One of the arena's symmetries: u along x (or y when swapped), each axis mirrored or not.
struct Orientation {
  bool swap = false;
  double sx = 1.0;
  double sy = 1.0;
  Vec2 Apply(const Vec2& q) const {
    return swap ? Vec2{sx * q.y, sy * q.x} : Vec2{sx * q.x, sy * q.y};
  }
};

// Shared by every kind: the rejection loop, agent spawning from candidate routes and obstacles.
class GeneratorBase : public ScenarioGenerator {
 public:
  explicit GeneratorBase(Params p) : p_(std::move(p)) {}

  ScenarioLayout Generate(std::mt19937_64& rng) const override {
    std::string failure;
    for (int attempt = 0; attempt < kLayoutAttempts; ++attempt) {
      ScenarioLayout layout;
      layout.kind = p_.kind;
      layout.width = p_.width;
      layout.height = p_.height;
      layout.walls = p_.walls;
      failure = PlaceAgents(rng, layout);
      if (failure.empty()) failure = PlaceObstacles(rng, layout);
      if (failure.empty()) return layout;
    }
    throw std::runtime_error(fmt::format("scenario '{}': no valid layout in {} attempts: {}",
                                         name(), kLayoutAttempts, failure));
  }

  std::string name() const override { return ScenarioName(p_.kind); }

 protected:
  // Draws a candidate route (start and goal in world coordinates) for body `i`: the agents, then
  // the pedestrians.
  using RouteSampler = std::function<Route(std::mt19937_64& rng, std::size_t i)>;
  // The route sampler of one new layout (drawing its layout-wide choices from `rng`).
  virtual RouteSampler BeginLayout(std::mt19937_64& rng) const = 0;

  const Params& params() const { return p_; }

 private:
  // Places the agents, then the pedestrians, as bodies 0, 1, ... of the route sampler.
  std::string PlaceAgents(std::mt19937_64& rng, ScenarioLayout& layout) const {
    const RouteSampler draw_route = BeginLayout(rng);
    for (std::size_t i = 0; i < p_.num_agents; ++i) {
      layout.agents.emplace_back();
      std::string why;
      for (int t = 0; t < kPlacementTries; ++t) {
        AgentSpawn& a = layout.agents.back();
        a.radius = Uniform(rng, p_.radius_min, p_.radius_max);
        const Route r = draw_route(rng, i);
        const double yaw = std::atan2(r.goal.y - r.start.y, r.goal.x - r.start.x) +
                           Uniform(rng, -p_.heading_jitter, p_.heading_jitter);
        a.start = {r.start.x, r.start.y, WrapAngle(yaw)};
        a.goal = r.goal;
        why = BodyViolation(layout, Bodies(layout), i, p_.clearance);
        if (why.empty()) break;
      }
      if (!why.empty()) return PlacementFailure(fmt::format("agent {}", i), p_.num_agents, why);
    }
    for (std::size_t k = 0; k < p_.num_pedestrians; ++k) {
      layout.pedestrians.emplace_back();
      std::string why;
      for (int t = 0; t < kPlacementTries; ++t) {
        PedestrianSpawn& p = layout.pedestrians.back();
        p.radius = Uniform(rng, p_.pedestrian_radius_min, p_.pedestrian_radius_max);
        p.preferred_speed = Uniform(rng, p_.pedestrian_speed_min, p_.pedestrian_speed_max);
        const Route r = draw_route(rng, p_.num_agents + k);
        p.start = r.start;
        p.goal = r.goal;
        why = BodyViolation(layout, Bodies(layout), p_.num_agents + k, p_.clearance);
        if (why.empty()) break;
      }
      if (!why.empty()) {
        return PlacementFailure(fmt::format("pedestrian {}", k), p_.num_pedestrians, why);
      }
    }
    return {};
  }

  // Why body `what` (of `count` of its kind) found no place, and what to change.
  std::string PlacementFailure(const std::string& what, std::size_t count,
                               const std::string& why) const {
    return fmt::format(
        "could not place {} of {} in {} tries ({}); lower sim.num_agents, {}"
        "sim.agent_radius_max_m, scenario.clearance_m or scenario.jitter_m, or "
        "enlarge sim.arena_width_m / sim.arena_height_m",
        what, count, kPlacementTries, why,
        p_.num_pedestrians > 0 ? "sim.pedestrians.count, sim.pedestrians.radius_max_m, " : "");
  }

  std::string PlaceObstacles(std::mt19937_64& rng, ScenarioLayout& layout) const {
    const std::vector<Body> bodies = Bodies(layout);
    for (std::size_t k = 0; k < p_.num_obstacles; ++k) {
      bool placed = false;
      for (int t = 0; t < kPlacementTries && !placed; ++t) {
        Obstacle o;
        o.shape = Unit(rng) < 0.5 ? ObstacleShape::kBox : ObstacleShape::kCylinder;
        o.pose.x = Uniform(rng, -p_.width / 2.0, p_.width / 2.0);
        o.pose.y = Uniform(rng, -p_.height / 2.0, p_.height / 2.0);
        if (o.shape == ObstacleShape::kBox) {
          o.pose.yaw = Uniform(rng, -M_PI, M_PI);
          o.half_x = Uniform(rng, p_.size_min, p_.size_max) / 2.0;
          o.half_y = Uniform(rng, p_.size_min, p_.size_max) / 2.0;
        } else {
          o.radius = Uniform(rng, p_.size_min, p_.size_max) / 2.0;
        }
        placed = std::all_of(bodies.begin(), bodies.end(), [&](const Body& b) {
          const double keep = b.radius + p_.clearance;
          return DistanceToObstacle(o, b.start) >= keep && DistanceToObstacle(o, b.goal) >= keep;
        });
        if (placed) layout.obstacles.push_back(o);
      }
      if (!placed) {
        return fmt::format(
            "could not place obstacle {} of {} clear of every start and goal by "
            "radius + scenario.clearance_m in {} tries; lower sim.num_obstacles or "
            "sim.obstacle_size_max_m, or enlarge sim.arena_width_m / "
            "sim.arena_height_m",
            k, p_.num_obstacles, kPlacementTries);
      }
    }
    return {};
  }

  Params p_;
};

// RANDOM: uniform starts, goals about route_length_m away in a uniform direction.
class RandomGenerator : public GeneratorBase {
 public:
  explicit RandomGenerator(Params p) : GeneratorBase(std::move(p)) {
    const Params& q = params();
    const double margin = q.body_radius_max + q.clearance;
    half_x_ = q.width / 2.0 - margin;
    half_y_ = q.height / 2.0 - margin;
    if (half_x_ <= 0.0 || half_y_ <= 0.0) {
      throw std::runtime_error(fmt::format(
          "scenario 'random': a {} x {} m arena has no room for an agent of radius {} with "
          "clearance {}; enlarge sim.arena_width_m / sim.arena_height_m or lower "
          "sim.agent_radius_max_m / scenario.clearance_m",
          q.width, q.height, q.body_radius_max, q.clearance));
    }
    length_ = std::min(q.route_length, 2.0 * std::min(half_x_, half_y_));
  }

 protected:
  RouteSampler BeginLayout(std::mt19937_64&) const override {
    return [this](std::mt19937_64& rng, std::size_t) {
      const Vec2 s{Uniform(rng, -half_x_, half_x_), Uniform(rng, -half_y_, half_y_)};
      const double phi = Uniform(rng, -M_PI, M_PI);
      const Vec2 g{s.x + length_ * std::cos(phi), s.y + length_ * std::sin(phi)};
      return Route{s, JitterInDisc(rng, g, params().jitter)};
    };
  }

 private:
  double half_x_ = 0.0;  // start centres lie in [-half_x_, half_x_] x [-half_y_, half_y_]
  double half_y_ = 0.0;
  double length_ = 0.0;  // route length after clamping
};

// PASSING, TOWARDS, CROSSING: fixed routes in a pattern frame, mapped by an arena symmetry.
class PatternGenerator : public GeneratorBase {
 public:
  explicit PatternGenerator(Params p) : GeneratorBase(std::move(p)) {
    const Params& q = params();
    const std::string label = ScenarioName(q.kind);
    const double margin = q.body_radius_max + q.clearance + q.jitter;
    const double spacing = 2.0 * q.body_radius_max + q.clearance + 2.0 * q.jitter;
    const bool crossing = q.kind == config::CROSSING;
    const double fit = crossing ? std::min(q.width, q.height) : std::max(q.width, q.height);
    const double length = std::min(q.route_length, fit - 2.0 * margin);
    if (length <= 0.0) {
      throw std::runtime_error(fmt::format(
          "scenario '{}': a {} x {} m arena leaves no room for a route once radius + clearance + "
          "jitter ({} m) is kept from each end; enlarge the arena or lower "
          "sim.agent_radius_max_m, scenario.clearance_m or scenario.jitter_m",
          label, q.width, q.height, margin));
    }
    const double h = length / 2.0;
    const std::size_t pairs = (q.num_bodies + 1) / 2;
    const auto centred = [](std::size_t k, std::size_t count, double step) {
      return (static_cast<double>(k) - (static_cast<double>(count) - 1.0) / 2.0) * step;
    };
    for (std::size_t i = 0; i < q.num_bodies; ++i) {
      const bool even = i % 2 == 0;
      const std::size_t k = i / 2;
      if (q.kind == config::TOWARDS) {
        const double v = centred(k, pairs, spacing);
        routes_.push_back(even ? Route{{-h, v}, {h, v}} : Route{{h, v}, {-h, v}});
      } else if (q.kind == config::PASSING) {
        const double v = centred(k, pairs, spacing + q.lane_offset);
        const double off = q.lane_offset / 2.0;
        routes_.push_back(even ? Route{{-h, v - off}, {h, v - off}}
                               : Route{{h, v + off}, {-h, v + off}});
      } else {
        const std::size_t lanes = even ? pairs : q.num_bodies / 2;
        const double w = centred(k, lanes, spacing);
        routes_.push_back(even ? Route{{-h, w}, {h, w}} : Route{{w, -h}, {w, h}});
      }
    }
    if (crossing && q.num_bodies >= 2) {
      // The outermost lanes' starts, (−h, −band) and (−band, −h), are the closest pair of starts
      // of different flows (goals likewise); they must stay a lane spacing apart.
      const double band = -centred(0, pairs, spacing);
      if (std::sqrt(2.0) * (h - band) < spacing) {
        throw std::runtime_error(fmt::format(
            "scenario 'crossing': {} lanes per flow, {:.2f} m apart, span {:.2f} m, too wide for "
            "routes {:.2f} m long (the two flows' outermost starts would overlap); lower "
            "sim.num_agents, sim.agent_radius_max_m, scenario.clearance_m or scenario.jitter_m, "
            "or raise scenario.route_length_m and the arena size",
            pairs, spacing, 2.0 * band, length));
      }
    }
    double eu = 0.0;
    double ev = 0.0;
    for (const Route& r : routes_) {
      eu = std::max({eu, std::abs(r.start.x), std::abs(r.goal.x)});
      ev = std::max({ev, std::abs(r.start.y), std::abs(r.goal.y)});
    }
    eu += margin;
    ev += margin;
    for (const bool swap : {false, true}) {
      const double ex = swap ? ev : eu;
      const double ey = swap ? eu : ev;
      if (ex > q.width / 2.0 + kFitTolerance || ey > q.height / 2.0 + kFitTolerance) continue;
      for (const double sx : {1.0, -1.0}) {
        for (const double sy : {1.0, -1.0}) orientations_.push_back({swap, sx, sy});
      }
    }
    if (orientations_.empty()) {
      throw std::runtime_error(
          fmt::format("scenario '{}': {} need {:.2f} x {:.2f} m but the arena is {} x {} m; lower "
                      "sim.num_agents, {}sim.agent_radius_max_m, scenario.lane_offset_m, "
                      "scenario.clearance_m or scenario.jitter_m, or enlarge sim.arena_width_m / "
                      "sim.arena_height_m",
                      label, Crowd(q), 2.0 * eu, 2.0 * ev, q.width, q.height,
                      q.num_pedestrians > 0 ? "sim.pedestrians.count, " : ""));
    }
  }

 protected:
  RouteSampler BeginLayout(std::mt19937_64& rng) const override {
    const auto pick =
        static_cast<std::size_t>(Unit(rng) * static_cast<double>(orientations_.size()));
    const Orientation o = orientations_[pick];
    return [this, o](std::mt19937_64& route_rng, std::size_t i) {
      const Route& r = routes_[i];
      const double j = params().jitter;
      const Vec2 s = JitterInDisc(route_rng, o.Apply(r.start), j);
      return Route{s, JitterInDisc(route_rng, o.Apply(r.goal), j)};
    };
  }

 private:
  std::vector<Route> routes_;              // per agent, in the pattern frame
  std::vector<Orientation> orientations_;  // the symmetries under which the pattern fits
};

}  // namespace

std::unique_ptr<ScenarioGenerator> MakeScenarioGenerator(config::ScenarioKind kind,
                                                         const config::Config& cfg) {
  Params p = ReadParams(kind, cfg);
  if (kind == config::RANDOM) return std::make_unique<RandomGenerator>(std::move(p));
  return std::make_unique<PatternGenerator>(std::move(p));
}

std::string ScenarioName(config::ScenarioKind kind) {
  switch (kind) {
    case config::RANDOM:
      return "random";
    case config::PASSING:
      return "passing";
    case config::TOWARDS:
      return "towards";
    case config::CROSSING:
      return "crossing";
  }
  return fmt::format("unknown({})", static_cast<int>(kind));
}

std::string ValidateLayout(const ScenarioLayout& layout, double clearance) {
  const std::vector<Body> bodies = Bodies(layout);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    std::string why = BodyViolation(layout, bodies, i, clearance);
    if (!why.empty()) return why;
  }
  return {};
}

double DistanceToObstacle(const Obstacle& o, const Vec2& p) {
  if (o.shape == ObstacleShape::kCylinder) {
    return Distance({o.pose.x, o.pose.y}, p) - o.radius;
  }
  const Vec2 q = ToLocal(o.pose, p);
  const double dx = std::abs(q.x) - o.half_x;
  const double dy = std::abs(q.y) - o.half_y;
  const double outside = std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
  const double inside = std::min(std::max(dx, dy), 0.0);
  return outside + inside;
}

}  // namespace socnav::sim
