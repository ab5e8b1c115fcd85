#include "sim/crowd_world.h"

#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace socnav::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Static faces span z in [-kHalfHeight, kHalfHeight]; rays run in the plane z = 0.
constexpr double kHalfHeight = 1.0;
// Largest distance between a meshed cylinder and its true surface, metres.
constexpr double kCylinderTolerance = 1e-3;
// Longest edge of the merged mesh in the plane (long thin triangles make a poor BVH), metres.
constexpr double kMergedMaxEdge = 0.5;
// Slack on the time limit so that summing step_s does not cost an extra step.
constexpr double kTimeSlack = 1e-6;

btVector3 ToBt(const Vec2& p) { return {btScalar(p.x), btScalar(p.y), 0}; }

// A chain of vertical faces seen from above: an obstacle's closed footprint or an arena wall.
struct Outline {
  std::vector<Vec2> points;
  bool closed = true;
};

// The obstacle's footprint. A cylinder becomes a regular polygon whose edges and vertices both
// lie within kCylinderTolerance of the circle.
Outline ObstacleOutline(const Obstacle& o) {
  std::vector<Vec2> local;
  if (o.shape == ObstacleShape::kBox) {
    local = {
        {o.half_x, o.half_y}, {-o.half_x, o.half_y}, {-o.half_x, -o.half_y}, {o.half_x, -o.half_y}};
  } else {
    // Deviation of a polygon with vertices at r / cos²(π/2n): r · tan²(π/2n) either way.
    const double half_step = std::atan(std::sqrt(kCylinderTolerance / o.radius));
    const int n = std::max(8, static_cast<int>(std::ceil(M_PI / (2.0 * half_step))));
    const double vertex_r = o.radius / std::pow(std::cos(M_PI / (2.0 * n)), 2);
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * M_PI * k / n;
      local.push_back({vertex_r * std::cos(a), vertex_r * std::sin(a)});
    }
  }
  Outline out;
  for (const Vec2& p : local) out.points.push_back(ToWorld(o.pose, p));
  return out;
}

// Every static outline of the layout: its obstacles and, when it has walls, the four sides of
// the arena.
std::vector<Outline> StaticOutlines(const ScenarioLayout& layout) {
  std::vector<Outline> out;
  for (const Obstacle& o : layout.obstacles) out.push_back(ObstacleOutline(o));
  if (layout.walls) {
    const double hw = 0.5 * layout.width;
    const double hh = 0.5 * layout.height;
    const Vec2 corners[] = {{hw, hh}, {-hw, hh}, {-hw, -hh}, {hw, -hh}};
    for (int k = 0; k < 4; ++k) out.push_back({{corners[k], corners[(k + 1) % 4]}, false});
  }
  return out;
}

// Adds the faces over `outline` to `mesh`: each edge, cut into pieces no longer than max_edge,
// as two triangles per piece.
void AddFaces(const Outline& outline, double max_edge, btTriangleMesh* mesh) {
  const btVector3 up(0, 0, kHalfHeight);
  const std::size_t n = outline.points.size();
  for (std::size_t k = 0; k + (outline.closed ? 0 : 1) < n; ++k) {
    const btVector3 p = ToBt(outline.points[k]);
    const btVector3 q = ToBt(outline.points[(k + 1) % n]);
    const int pieces = std::max(1, static_cast<int>(std::ceil((q - p).length() / max_edge)));
    for (int j = 0; j < pieces; ++j) {
      const btVector3 a = p.lerp(q, btScalar(j) / pieces);
      const btVector3 b = p.lerp(q, btScalar(j + 1) / pieces);
      mesh->addTriangle(a - up, b - up, b + up);
      mesh->addTriangle(a - up, b + up, a + up);
    }
  }
}

// A BVH over `mesh` (which it points into). Unquantized: the trees are small, and ray walks run
// about 7 % fewer instructions than over quantized ones.
std::unique_ptr<btBvhTriangleMeshShape> MakeBvh(btTriangleMesh* mesh) {
  return std::make_unique<btBvhTriangleMeshShape>(mesh, /*useQuantizedAabbCompression=*/false);
}

// The static part of the world as the laser sees it.
class StaticScene {
 public:
  virtual ~StaticScene() = default;
  // Replaces the scene by prisms over `outlines`.
  virtual void Build(const std::vector<Outline>& outlines) = 0;
  // Distance along the unit direction `dir` from `from` to the first surface, or `max_t` when
  // there is none closer.
  virtual double Cast(const Vec2& from, const Vec2& dir, double max_t) = 0;
};

// Nearest hit of a ray against a triangle mesh, as a fraction of the ray.
class ClosestTriangle : public btTriangleRaycastCallback {
 public:
  using btTriangleRaycastCallback::btTriangleRaycastCallback;
  btScalar reportHit(const btVector3&, btScalar fraction, int, int) override { return fraction; }
};

// All obstacles merged into one BVH triangle mesh, queried directly (no broadphase).
class MergedScene final : public StaticScene {
 public:
  void Build(const std::vector<Outline>& outlines) override {
    shape_.reset();
    mesh_ = std::make_unique<btTriangleMesh>();
    for (const Outline& outline : outlines) AddFaces(outline, kMergedMaxEdge, mesh_.get());
    if (mesh_->getNumTriangles() > 0) shape_ = MakeBvh(mesh_.get());
  }

  double Cast(const Vec2& from, const Vec2& dir, double max_t) override {
    if (!shape_ || max_t <= 0.0) return max_t;
    const btVector3 a = ToBt(from);
    const btVector3 b = ToBt({from.x + dir.x * max_t, from.y + dir.y * max_t});
    ClosestTriangle hit(a, b);
    shape_->performRaycast(&hit, a, b);
    return max_t * hit.m_hitFraction;
  }

 private:
  std::unique_ptr<btTriangleMesh> mesh_;  // outlives shape_, which points into it
  std::unique_ptr<btBvhTriangleMeshShape> shape_;
};

// One collision object per obstacle and per wall, each its own BVH mesh with uncut edges, in a
// collision world with a broadphase. Not convex shapes: Bullet's ray test against btBoxShape or
// btCylinderShapeZ stops up to 1 cm short of the surface (and its GJK variant misses long
// walls), so the objects are the merged scene's faces and give the same answers.
class SeparateScene final : public StaticScene {
 public:
  SeparateScene()
      : config_(SmallPools()),
        dispatcher_(&config_),
        world_(&dispatcher_, &broadphase_, &config_) {}
  ~SeparateScene() override { Clear(); }

  void Build(const std::vector<Outline>& outlines) override {
    Clear();
    for (const Outline& outline : outlines) {
      Part part;
      part.mesh = std::make_unique<btTriangleMesh>();
      AddFaces(outline, kInf, part.mesh.get());
      part.shape = MakeBvh(part.mesh.get());
      part.object = std::make_unique<btCollisionObject>();
      part.object->setCollisionShape(part.shape.get());
      part.object->setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
      world_.addCollisionObject(part.object.get(), btBroadphaseProxy::StaticFilter,
                                btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
      parts_.push_back(std::move(part));
    }
  }

  double Cast(const Vec2& from, const Vec2& dir, double max_t) override {
    if (parts_.empty() || max_t <= 0.0) return max_t;
    const btVector3 a = ToBt(from);
    const btVector3 b = ToBt({from.x + dir.x * max_t, from.y + dir.y * max_t});
    btCollisionWorld::ClosestRayResultCallback hit(a, b);
    world_.rayTest(a, b, hit);
    return hit.hasHit() ? max_t * hit.m_closestHitFraction : max_t;
  }

 private:
  struct Part {
    std::unique_ptr<btTriangleMesh> mesh;  // declared first: shape points into it
    std::unique_ptr<btBvhTriangleMeshShape> shape;
    std::unique_ptr<btCollisionObject> object;
  };

  // The world only answers ray queries, so it needs no contact pools to speak of.
  static btDefaultCollisionConstructionInfo SmallPools() {
    btDefaultCollisionConstructionInfo info;
    info.m_defaultMaxPersistentManifoldPoolSize = 16;
    info.m_defaultMaxCollisionAlgorithmPoolSize = 16;
    return info;
  }

  void Clear() {
    for (const Part& part : parts_) world_.removeCollisionObject(part.object.get());
    parts_.clear();
  }

  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btCollisionWorld world_;
  std::vector<Part> parts_;
};

// Distance along the unit direction `dir` from `from` to a circle (0 when `from` is inside it),
// or +inf when the ray misses.
double RayCircle(const Vec2& from, const Vec2& dir, const Vec2& centre, double radius) {
  const double fx = from.x - centre.x;
  const double fy = from.y - centre.y;
  const double c = fx * fx + fy * fy - radius * radius;
  if (c <= 0.0) return 0.0;
  const double b = fx * dir.x + fy * dir.y;
  const double disc = b * b - c;
  if (b >= 0.0 || disc < 0.0) return kInf;
  return -b - std::sqrt(disc);
}

double CentreDistance(const AgentState& a, const AgentState& b) {
  return Distance({a.pose.x, a.pose.y}, {b.pose.x, b.pose.y});
}

// Calls visit(centre, radius) for every body agent `self` can see or hit: the other running
// agents, then the pedestrians.
template <typename Visit>
void ForEachOtherBody(const std::vector<AgentState>& agents,
                      const std::vector<PedestrianState>& pedestrians, std::size_t self,
                      Visit visit) {
  for (std::size_t j = 0; j < agents.size(); ++j) {
    const AgentState& o = agents[j];
    if (j == self || o.status != AgentStatus::kRunning) continue;
    visit(Vec2{o.pose.x, o.pose.y}, o.radius);
  }
  for (const PedestrianState& p : pedestrians) visit(p.position, p.radius);
}

}  // namespace

struct CrowdWorld::Bullet {
  std::unique_ptr<StaticScene> statics;
  std::vector<Vec2> beam_dirs;  // (cos, sin) of each beam angle, in the agent's frame
};

CrowdWorld::CrowdWorld(const config::SimConfig& sim, const config::LaserConfig& laser)
    : sim_(sim),
      laser_(laser),
      limits_(LimitsFromConfig(sim)),
      beam_angles_(BeamAngles(laser)),
      crowd_(sim.pedestrians()),
      bullet_(std::make_unique<Bullet>()) {
  if (sim.merge_static_obstacles()) {
    bullet_->statics = std::make_unique<MergedScene>();
  } else {
    bullet_->statics = std::make_unique<SeparateScene>();
  }
  for (const double a : beam_angles_) bullet_->beam_dirs.push_back({std::cos(a), std::sin(a)});
}

CrowdWorld::~CrowdWorld() = default;

void CrowdWorld::Reset(const ScenarioLayout& layout, uint64_t seed) {
  layout_ = layout;
  agents_.clear();
  for (const AgentSpawn& spawn : layout.agents) {
    AgentState agent;
    agent.pose = spawn.start;
    agent.goal = spawn.goal;
    agent.radius = spawn.radius;
    agents_.push_back(agent);
  }
  crowd_.Reset(layout);
  time_s_ = 0.0;
  noise_rng_.seed(seed);
  bullet_->statics->Build(StaticOutlines(layout));
}

void CrowdWorld::Step(const std::vector<Velocity>& commands) {
  if (commands.size() != agents_.size()) {
    throw std::invalid_argument("CrowdWorld::Step: got " + std::to_string(commands.size()) +
                                " commands for " + std::to_string(agents_.size()) + " agents");
  }
  const double dt = sim_.step_s();
  crowd_.Step(agents_, dt);
  std::vector<std::size_t> moving;
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    AgentState& a = agents_[i];
    if (a.status != AgentStatus::kRunning) continue;
    a.velocity = ApplyLimits(a.velocity, commands[i], limits_);
    a.pose = IntegrateUnicycle(a.pose, a.velocity, dt);
    a.path_length += a.velocity.v * dt;
    moving.push_back(i);
  }
  time_s_ += dt;

  // Collisions use the true shapes at the end of the step; touching counts.
  const double hw = 0.5 * layout_.width;
  const double hh = 0.5 * layout_.height;
  std::vector<AgentStatus> next(agents_.size(), AgentStatus::kRunning);
  for (const std::size_t i : moving) {
    const AgentState& a = agents_[i];
    bool hit = std::any_of(layout_.obstacles.begin(), layout_.obstacles.end(), [&](const auto& o) {
      return DistanceToObstacle(o, {a.pose.x, a.pose.y}) <= a.radius;
    });
    hit = hit || (layout_.walls &&
                  (std::abs(a.pose.x) + a.radius >= hw || std::abs(a.pose.y) + a.radius >= hh));
    hit = hit || std::any_of(moving.begin(), moving.end(), [&](std::size_t j) {
            return j != i && CentreDistance(a, agents_[j]) <= a.radius + agents_[j].radius;
          });
    const std::vector<PedestrianState>& pedestrians = crowd_.pedestrians();
    const bool hit_pedestrian =
        std::any_of(pedestrians.begin(), pedestrians.end(), [&](const PedestrianState& p) {
          return Distance({a.pose.x, a.pose.y}, p.position) <= a.radius + p.radius;
        });
    if (hit || hit_pedestrian) {
      next[i] = AgentStatus::kCollided;
      agents_[i].hit_pedestrian = hit_pedestrian;
    } else if (Distance({a.pose.x, a.pose.y}, a.goal) <= sim_.goal_radius_m()) {
      next[i] = AgentStatus::kArrived;
    } else if (time_s_ >= sim_.time_limit_s() - kTimeSlack) {
      next[i] = AgentStatus::kTimedOut;
    }
  }
  for (const std::size_t i : moving) {
    agents_[i].status = next[i];
    if (next[i] != AgentStatus::kRunning) agents_[i].velocity = {};
  }
}

void CrowdWorld::Scan(std::size_t agent, sim::Scan* out) {
  const AgentState& self = agents_.at(agent);
  const double range_max = laser_.range_max_m();
  const Vec2 origin{self.pose.x, self.pose.y};
  struct Circle {
    Vec2 centre;
    double radius;
  };
  std::vector<Circle> others;
  ForEachOtherBody(agents_, crowd_.pedestrians(), agent, [&](const Vec2& centre, double radius) {
    if (Distance(origin, centre) - radius < range_max) others.push_back({centre, radius});
  });

  const double c = std::cos(self.pose.yaw);
  const double s = std::sin(self.pose.yaw);
  const bool noisy = laser_.noise_std_m() > 0.0;
  std::normal_distribution<double> noise(0.0, noisy ? laser_.noise_std_m() : 1.0);
  out->resize(bullet_->beam_dirs.size());
  for (std::size_t k = 0; k < bullet_->beam_dirs.size(); ++k) {
    const Vec2& b = bullet_->beam_dirs[k];
    const Vec2 dir{c * b.x - s * b.y, s * b.x + c * b.y};
    double t = range_max;  // agents first: a nearer one shortens the static ray
    for (const Circle& o : others) t = std::min(t, RayCircle(origin, dir, o.centre, o.radius));
    t = bullet_->statics->Cast(origin, dir, t);
    if (t < range_max && noisy) t += noise(noise_rng_);
    (*out)[k] = static_cast<float>(std::clamp(t, laser_.range_min_m(), range_max));
  }
}

double CrowdWorld::NearestDynamicDistance(std::size_t agent) const {
  const AgentState& self = agents_.at(agent);
  const double lo = laser_.fov_min_deg() * M_PI / 180.0;
  const double hi = laser_.fov_max_deg() * M_PI / 180.0;
  double best = kInf;
  ForEachOtherBody(agents_, crowd_.pedestrians(), agent, [&](const Vec2& centre, double radius) {
    const Vec2 p = ToLocal(self.pose, centre);
    const double bearing = std::atan2(p.y, p.x);
    const double d = std::hypot(p.x, p.y);
    if (bearing < lo || bearing > hi || d > laser_.range_max_m()) return;
    best = std::min(best, std::max(0.0, d - radius));
  });
  return best;
}

double CrowdWorld::MinSeparation(std::size_t agent) const {
  const AgentState& self = agents_.at(agent);
  double best = kInf;
  ForEachOtherBody(agents_, crowd_.pedestrians(), agent, [&](const Vec2& centre, double radius) {
    best = std::min(best, Distance({self.pose.x, self.pose.y}, centre) - self.radius - radius);
  });
  return best;
}

bool CrowdWorld::done() const {
  return std::none_of(agents_.begin(), agents_.end(),
                      [](const AgentState& a) { return a.status == AgentStatus::kRunning; });
}

}  // namespace socnav::sim
