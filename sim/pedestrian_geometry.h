#pragma once
// Static obstacles and goals as the pedestrian models (sim/orca.h, sim/social_force.h) see them:
// plain 2-D geometry on Eigen vectors, no Bullet, no config.

#include <Eigen/Core>
#include <vector>

namespace socnav::sim {

// A closed polygon, or with two vertices a line segment. The obstacle lies on the left of each
// edge: counter-clockwise vertices make a solid polygon (a box), clockwise ones a wall that
// encloses free space (the arena's boundary).
struct PolygonObstacle {
  std::vector<Eigen::Vector2d> vertices;
};

// A solid disc (a cylinder's footprint).
struct CircleObstacle {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
};

// Every static obstacle of one world.
struct PedestrianObstacles {
  std::vector<PolygonObstacle> polygons;
  std::vector<CircleObstacle> circles;
};

// Throws std::invalid_argument naming the first polygon with fewer than two vertices or a
// repeated vertex, or the first circle whose radius is not positive.
void ValidateObstacles(const PedestrianObstacles& obstacles);

// The counter-clockwise corners of a box centred on `center`, turned by `yaw` radians, with
// half-extents `half_x`, `half_y` along its own axes.
PolygonObstacle BoxPolygon(const Eigen::Vector2d& center, double yaw, double half_x, double half_y);

// The clockwise corners of the boundary of [-width/2, width/2] x [-height/2, height/2]: the
// arena's walls, with free space inside.
PolygonObstacle ArenaWalls(double width, double height);

// Where a point stands against an obstacle: the nearest point of its boundary and the signed
// distance to it (negative inside the obstacle).
struct ObstacleContact {
  Eigen::Vector2d nearest = Eigen::Vector2d::Zero();
  double signed_distance = 0.0;
};

// The contact of point `p` with polygon `polygon` (a segment has no inside).
ObstacleContact ContactWith(const PolygonObstacle& polygon, const Eigen::Vector2d& p);

// The contact of point `p` with circle `circle`.
ObstacleContact ContactWith(const CircleObstacle& circle, const Eigen::Vector2d& p);

// The signed distance from `p` to the nearest of `obstacles` (negative inside one; infinite
// when there are none).
double ObstacleDistance(const PedestrianObstacles& obstacles, const Eigen::Vector2d& p);

// Velocity towards `goal` at `preferred_speed`, slowing down within the last second so as to
// arrive (CrowdNav's preferred velocity for ORCA humans: the unit direction, or the goal offset
// itself once closer than 1 m, at 1 m/s).
Eigen::Vector2d GoalSeekingVelocity(const Eigen::Vector2d& position, const Eigen::Vector2d& goal,
                                    double preferred_speed);

// det([a b]): positive when b points to the left of a.
inline double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace socnav::sim
