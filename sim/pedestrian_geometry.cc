#include "sim/pedestrian_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace socnav::sim {
namespace {

// Twice the polygon's signed area: positive when its vertices turn counter-clockwise.
double TwiceSignedArea(const std::vector<Eigen::Vector2d>& v) {
  double sum = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) sum += Cross(v[i], v[(i + 1) % v.size()]);
  return sum;
}

// Whether `p` lies inside the closed polygon `v` (crossing number).
bool InsidePolygon(const std::vector<Eigen::Vector2d>& v, const Eigen::Vector2d& p) {
  bool inside = false;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i++) {
    if ((v[i].y() > p.y()) != (v[j].y() > p.y()) &&
        p.x() < v[j].x() + (p.y() - v[j].y()) * (v[i].x() - v[j].x()) / (v[i].y() - v[j].y())) {
      inside = !inside;
    }
  }
  return inside;
}

}  // namespace

void ValidateObstacles(const PedestrianObstacles& obstacles) {
  for (std::size_t i = 0; i < obstacles.polygons.size(); ++i) {
    const std::vector<Eigen::Vector2d>& v = obstacles.polygons[i].vertices;
    const std::string name = "obstacle polygon " + std::to_string(i);
    if (v.size() < 2) {
      throw std::invalid_argument(name + " has " + std::to_string(v.size()) +
                                  " vertices; it needs at least 2");
    }
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (!v[k].allFinite()) throw std::invalid_argument(name + " has a non-finite vertex");
      if (v[k] == v[(k + 1) % v.size()]) {
        throw std::invalid_argument(name + " repeats vertex " + std::to_string(k));
      }
    }
  }
  for (std::size_t i = 0; i < obstacles.circles.size(); ++i) {
    const CircleObstacle& c = obstacles.circles[i];
    if (!(c.radius > 0.0) || !std::isfinite(c.radius) || !c.center.allFinite()) {
      throw std::invalid_argument("obstacle circle " + std::to_string(i) + " radius " +
                                  std::to_string(c.radius) +
                                  ": must be positive, with a finite centre");
    }
  }
}

PolygonObstacle BoxPolygon(const Eigen::Vector2d& center, double yaw, double half_x,
                           double half_y) {
  const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector2d ay(-ax.y(), ax.x());
  return {{center + half_x * ax - half_y * ay, center + half_x * ax + half_y * ay,
           center - half_x * ax + half_y * ay, center - half_x * ax - half_y * ay}};
}

PolygonObstacle ArenaWalls(double width, double height) {
  const double x = width / 2;
  const double y = height / 2;
  return {{{-x, -y}, {-x, y}, {x, y}, {x, -y}}};
}

ObstacleContact ContactWith(const PolygonObstacle& polygon, const Eigen::Vector2d& p) {
  const std::vector<Eigen::Vector2d>& v = polygon.vertices;
  ObstacleContact contact;
  double best = std::numeric_limits<double>::infinity();
  const std::size_t edges = v.size() == 2 ? 1 : v.size();
  for (std::size_t i = 0; i < edges; ++i) {
    const Eigen::Vector2d& a = v[i];
    const Eigen::Vector2d edge = v[(i + 1) % v.size()] - a;
    const double s = std::clamp((p - a).dot(edge) / edge.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector2d q = a + s * edge;
    const double d = (p - q).norm();
    if (d < best) {
      best = d;
      contact.nearest = q;
    }
  }
  const bool solid_inside = v.size() > 2 && InsidePolygon(v, p) == (TwiceSignedArea(v) > 0.0);
  contact.signed_distance = solid_inside ? -best : best;
  return contact;
}

ObstacleContact ContactWith(const CircleObstacle& circle, const Eigen::Vector2d& p) {
  const Eigen::Vector2d offset = p - circle.center;
  const double d = offset.norm();
  const Eigen::Vector2d dir = d > 0.0 ? Eigen::Vector2d(offset / d) : Eigen::Vector2d::UnitX();
  return {circle.center + circle.radius * dir, d - circle.radius};
}

double ObstacleDistance(const PedestrianObstacles& obstacles, const Eigen::Vector2d& p) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const PolygonObstacle& polygon : obstacles.polygons) {
    nearest = std::min(nearest, ContactWith(polygon, p).signed_distance);
  }
  for (const CircleObstacle& circle : obstacles.circles) {
    nearest = std::min(nearest, ContactWith(circle, p).signed_distance);
  }
  return nearest;
}

Eigen::Vector2d GoalSeekingVelocity(const Eigen::Vector2d& position, const Eigen::Vector2d& goal,
                                    double preferred_speed) {
  const Eigen::Vector2d offset = goal - position;
  const double distance = offset.norm();
  if (distance <= 0.0) return Eigen::Vector2d::Zero();
  const double arrival_time_s = 1.0;
  return offset / distance * std::min(preferred_speed, distance / arrival_time_s);
}

}  // namespace socnav::sim
