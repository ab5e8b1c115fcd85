#include "sim/orca.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace socnav::sim {
namespace {

// `v` scaled to unit length, or `fallback` when `v` has none.
Eigen::Vector2d UnitOr(const Eigen::Vector2d& v, const Eigen::Vector2d& fallback) {
  const double norm = v.norm();
  return norm > kOrcaEpsilon ? Eigen::Vector2d(v / norm) : fallback;
}

// Unit direction of the tangent from the origin to the circle of `radius` round `center` that
// passes the circle on its right (the velocity obstacle's left leg); `center` lies outside.
Eigen::Vector2d LeftTangent(const Eigen::Vector2d& center, double radius) {
  const double dist_sq = center.squaredNorm();
  const double leg = std::sqrt(std::max(dist_sq - radius * radius, 0.0));
  return Eigen::Vector2d(center.x() * leg - center.y() * radius,
                         center.x() * radius + center.y() * leg) /
         dist_sq;
}

// The other tangent, passing the circle on its left (pointing away from the origin).
Eigen::Vector2d RightTangent(const Eigen::Vector2d& center, double radius) {
  const double dist_sq = center.squaredNorm();
  const double leg = std::sqrt(std::max(dist_sq - radius * radius, 0.0));
  return Eigen::Vector2d(center.x() * leg + center.y() * radius,
                         -center.x() * radius + center.y() * leg) /
         dist_sq;
}

// The smallest change `u` of the relative velocity that leaves the velocity obstacle of a disc
// of `combined_radius` at `relative_position` (truncated at 1/inv_horizon seconds), and the
// direction of the boundary there. When the discs already overlap, `u` separates them within
// one step of 1/inv_step seconds.
struct VelocityObstacleExit {
  Eigen::Vector2d u;
  Eigen::Vector2d direction;
};
VelocityObstacleExit ExitVelocityObstacle(const Eigen::Vector2d& relative_position,
                                          const Eigen::Vector2d& relative_velocity,
                                          double combined_radius, double inv_horizon,
                                          double inv_step) {
  const double dist_sq = relative_position.squaredNorm();
  const double combined_sq = combined_radius * combined_radius;
  const Eigen::Vector2d away = UnitOr(-relative_position, Eigen::Vector2d::UnitX());
  VelocityObstacleExit exit;
  if (dist_sq <= combined_sq) {
    const Eigen::Vector2d w = relative_velocity - inv_step * relative_position;
    const Eigen::Vector2d unit_w = UnitOr(w, away);
    exit.direction = Eigen::Vector2d(unit_w.y(), -unit_w.x());
    exit.u = (combined_radius * inv_step - w.norm()) * unit_w;
    return exit;
  }
  const Eigen::Vector2d w = relative_velocity - inv_horizon * relative_position;
  const double w_dot_position = w.dot(relative_position);
  if (w_dot_position < 0.0 && w_dot_position * w_dot_position > combined_sq * w.squaredNorm()) {
    // Nearest the truncating cut-off circle.
    const Eigen::Vector2d unit_w = UnitOr(w, away);
    exit.direction = Eigen::Vector2d(unit_w.y(), -unit_w.x());
    exit.u = (combined_radius * inv_horizon - w.norm()) * unit_w;
    return exit;
  }
  // Nearest one of the legs.
  exit.direction = Cross(relative_position, w) > 0.0
                       ? LeftTangent(relative_position, combined_radius)
                       : Eigen::Vector2d(-RightTangent(relative_position, combined_radius));
  exit.u = relative_velocity.dot(exit.direction) * exit.direction - relative_velocity;
  return exit;
}

// The agents other than `self` within params.neighbor_dist_m, nearest first, at most
// params.max_neighbors, as (squared distance, index).
void NearestNeighbors(const std::vector<OrcaAgent>& agents, std::size_t self,
                      const OrcaParams& params, std::vector<std::pair<double, std::size_t>>* out) {
  out->clear();
  const double range_sq = params.neighbor_dist_m * params.neighbor_dist_m;
  for (std::size_t j = 0; j < agents.size(); ++j) {
    if (j == self) continue;
    const double dist_sq = (agents[j].position - agents[self].position).squaredNorm();
    if (dist_sq < range_sq) out->emplace_back(dist_sq, j);
  }
  const std::size_t keep = std::min(out->size(), static_cast<std::size_t>(params.max_neighbors));
  std::partial_sort(out->begin(), out->begin() + keep, out->end());
  out->resize(keep);
}

void Require(bool ok, const std::string& what, double value, const char* rule) {
  if (!ok) throw std::invalid_argument(fmt::format("{} = {}: {}", what, value, rule));
}

}  // namespace

void ValidateOrcaParams(const OrcaParams& p) {
  Require(std::isfinite(p.neighbor_dist_m) && p.neighbor_dist_m >= 0.0, "orca neighbor_dist_m",
          p.neighbor_dist_m, "must be finite and not negative");
  Require(p.max_neighbors >= 0, "orca max_neighbors", p.max_neighbors, "must not be negative");
  Require(std::isfinite(p.time_horizon_s) && p.time_horizon_s > 0.0, "orca time_horizon_s",
          p.time_horizon_s, "must be finite and positive");
  Require(std::isfinite(p.time_horizon_obst_s) && p.time_horizon_obst_s > 0.0,
          "orca time_horizon_obst_s", p.time_horizon_obst_s, "must be finite and positive");
  Require(std::isfinite(p.safety_margin_m) && p.safety_margin_m >= 0.0, "orca safety_margin_m",
          p.safety_margin_m, "must be finite and not negative");
}

void ValidateOrcaAgent(const OrcaAgent& a, std::size_t index) {
  const std::string name = fmt::format("orca agent {} ", index);
  Require(std::isfinite(a.radius) && a.radius > 0.0, name + "radius", a.radius,
          "must be finite and positive");
  Require(std::isfinite(a.max_speed) && a.max_speed >= 0.0, name + "max_speed", a.max_speed,
          "must be finite and not negative");
  if (!a.position.allFinite() || !a.velocity.allFinite() || !a.preferred_velocity.allFinite()) {
    throw std::invalid_argument(name + "has a non-finite position or velocity");
  }
}

OrcaObstacles::OrcaObstacles(const PedestrianObstacles& obstacles) : circles_(obstacles.circles) {
  ValidateObstacles(obstacles);
  for (const PolygonObstacle& polygon : obstacles.polygons) {
    const std::size_t base = vertices_.size();
    const std::size_t n = polygon.vertices.size();
    for (std::size_t k = 0; k < n; ++k) {
      Vertex v;
      v.point = polygon.vertices[k];
      v.next = base + (k + 1) % n;
      v.prev = base + (k + n - 1) % n;
      const Eigen::Vector2d& next = polygon.vertices[(k + 1) % n];
      const Eigen::Vector2d& prev = polygon.vertices[(k + n - 1) % n];
      v.unit_dir = (next - v.point).normalized();
      v.convex = n == 2 || Cross(v.point - prev, next - v.point) >= 0.0;
      vertices_.push_back(v);
    }
  }
}

void OrcaObstacles::AppendLines(const OrcaAgent& agent, double radius, double time_horizon_s,
                                std::vector<OrcaLine>* lines) const {
  const double inv_horizon = 1.0 / time_horizon_s;
  const double range = time_horizon_s * agent.max_speed + radius;
  // Edges that face the agent within range, nearest first (RVO2's obstacle neighbours).
  std::vector<std::pair<double, std::size_t>> edges;
  for (std::size_t i = 0; i < vertices_.size(); ++i) {
    const Eigen::Vector2d& a = vertices_[i].point;
    const Eigen::Vector2d edge = vertices_[vertices_[i].next].point - a;
    if (Cross(edge, agent.position - a) >= 0.0) continue;  // on the obstacle's side
    const double s = std::clamp((agent.position - a).dot(edge) / edge.squaredNorm(), 0.0, 1.0);
    const double dist_sq = (agent.position - (a + s * edge)).squaredNorm();
    if (dist_sq < range * range) edges.emplace_back(dist_sq, i);
  }
  std::sort(edges.begin(), edges.end());
  for (const auto& [dist_sq, i] : edges) AppendEdgeLine(agent, radius, inv_horizon, i, lines);
  for (const CircleObstacle& c : circles_) {
    const Eigen::Vector2d relative_position = c.center - agent.position;
    const double distance = relative_position.norm();
    if (distance - c.radius >= range) continue;
    if (distance <= c.radius + radius) {
      // Touching: no velocity further in, as for a polygon's vertex.
      const Eigen::Vector2d away = UnitOr(-relative_position, Eigen::Vector2d::UnitX());
      lines->push_back({Eigen::Vector2d::Zero(), {away.y(), -away.x()}});
      continue;
    }
    // The disc does not move: the agent takes all of the change.
    const VelocityObstacleExit exit = ExitVelocityObstacle(
        relative_position, agent.velocity, c.radius + radius, inv_horizon, inv_horizon);
    lines->push_back({agent.velocity + exit.u, exit.direction});
  }
}

void OrcaObstacles::AppendEdgeLine(const OrcaAgent& agent, double radius, double inv_horizon,
                                   std::size_t first, std::vector<OrcaLine>* lines) const {
  const Vertex* left = &vertices_[first];
  const Vertex* right = &vertices_[left->next];
  const Eigen::Vector2d rel1 = left->point - agent.position;
  const Eigen::Vector2d rel2 = right->point - agent.position;
  // Skip the edge when both its cut-off discs lie wholly beyond a line already there.
  for (const OrcaLine& line : *lines) {
    if (Cross(inv_horizon * rel1 - line.point, line.direction) - inv_horizon * radius >=
            -kOrcaEpsilon &&
        Cross(inv_horizon * rel2 - line.point, line.direction) - inv_horizon * radius >=
            -kOrcaEpsilon) {
      return;
    }
  }
  const double radius_sq = radius * radius;
  const Eigen::Vector2d edge = right->point - left->point;
  const double s = -rel1.dot(edge) / edge.squaredNorm();
  const double dist_sq_line = (-rel1 - s * edge).squaredNorm();
  OrcaLine line;  // through the origin while touching: no velocity further in
  if (s < 0.0 && rel1.squaredNorm() <= radius_sq) {
    if (left->convex) {
      line.direction = Eigen::Vector2d(-rel1.y(), rel1.x()).normalized();
      lines->push_back(line);
    }
    return;
  }
  if (s > 1.0 && rel2.squaredNorm() <= radius_sq) {
    // The next edge takes care of its own first vertex unless the agent is behind it.
    if (right->convex && Cross(rel2, right->unit_dir) >= 0.0) {
      line.direction = Eigen::Vector2d(-rel2.y(), rel2.x()).normalized();
      lines->push_back(line);
    }
    return;
  }
  if (s >= 0.0 && s < 1.0 && dist_sq_line <= radius_sq) {
    line.direction = -left->unit_dir;
    lines->push_back(line);
    return;
  }

  // No contact: the velocity obstacle's legs. Seen obliquely, one vertex makes both.
  Eigen::Vector2d left_leg;
  Eigen::Vector2d right_leg;
  if (s < 0.0 && dist_sq_line <= radius_sq) {
    if (!left->convex) return;
    right = left;
    left_leg = LeftTangent(rel1, radius);
    right_leg = RightTangent(rel1, radius);
  } else if (s > 1.0 && dist_sq_line <= radius_sq) {
    if (!right->convex) return;
    left = right;
    left_leg = LeftTangent(rel2, radius);
    right_leg = RightTangent(rel2, radius);
  } else {
    // A concave vertex's leg continues the cut-off line.
    left_leg = left->convex ? LeftTangent(rel1, radius) : Eigen::Vector2d(-left->unit_dir);
    right_leg = right->convex ? RightTangent(rel2, radius) : left->unit_dir;
  }
  // A convex vertex's leg never points into the neighbouring edge; it then follows that edge,
  // a foreign leg, whose own line is that edge's business.
  const Vertex& left_neighbor = vertices_[left->prev];
  bool left_foreign = false;
  bool right_foreign = false;
  if (left->convex && Cross(left_leg, -left_neighbor.unit_dir) >= 0.0) {
    left_leg = -left_neighbor.unit_dir;
    left_foreign = true;
  }
  if (right->convex && Cross(right_leg, right->unit_dir) <= 0.0) {
    right_leg = right->unit_dir;
    right_foreign = true;
  }

  // Project the current velocity onto the truncated obstacle: a cut-off disc, a leg or the
  // cut-off line, whichever is nearest.
  const Eigen::Vector2d& v = agent.velocity;
  const Eigen::Vector2d left_cutoff = inv_horizon * (left->point - agent.position);
  const Eigen::Vector2d right_cutoff = inv_horizon * (right->point - agent.position);
  const Eigen::Vector2d cutoff = right_cutoff - left_cutoff;
  const bool one_vertex = left == right;
  const double t = one_vertex ? 0.5 : (v - left_cutoff).dot(cutoff) / cutoff.squaredNorm();
  const double t_left = (v - left_cutoff).dot(left_leg);
  const double t_right = (v - right_cutoff).dot(right_leg);
  const double cutoff_radius = radius * inv_horizon;
  const auto push_disc_line = [&](const Eigen::Vector2d& center) {
    const Eigen::Vector2d unit_w = UnitOr(v - center, UnitOr(-center, Eigen::Vector2d::UnitX()));
    lines->push_back({center + cutoff_radius * unit_w, {unit_w.y(), -unit_w.x()}});
  };
  if ((t < 0.0 && t_left < 0.0) || (one_vertex && t_left < 0.0 && t_right < 0.0)) {
    push_disc_line(left_cutoff);
    return;
  }
  if (t > 1.0 && t_right < 0.0) {
    push_disc_line(right_cutoff);
    return;
  }
  constexpr double kFar = std::numeric_limits<double>::infinity();
  const double dist_cutoff =
      (t < 0.0 || t > 1.0 || one_vertex) ? kFar : (v - (left_cutoff + t * cutoff)).squaredNorm();
  const double dist_left =
      t_left < 0.0 ? kFar : (v - (left_cutoff + t_left * left_leg)).squaredNorm();
  const double dist_right =
      t_right < 0.0 ? kFar : (v - (right_cutoff + t_right * right_leg)).squaredNorm();
  const auto push_shifted = [&](const Eigen::Vector2d& origin, const Eigen::Vector2d& direction) {
    const Eigen::Vector2d left_normal(-direction.y(), direction.x());
    lines->push_back({origin + cutoff_radius * left_normal, direction});
  };
  if (dist_cutoff <= dist_left && dist_cutoff <= dist_right) {
    push_shifted(left_cutoff, -left->unit_dir);
  } else if (dist_left <= dist_right) {
    if (!left_foreign) push_shifted(left_cutoff, left_leg);
  } else if (!right_foreign) {
    push_shifted(right_cutoff, -right_leg);
  }
}

std::vector<Eigen::Vector2d> OrcaVelocities(const std::vector<OrcaAgent>& agents,
                                            const OrcaObstacles& obstacles,
                                            const OrcaParams& params, double time_step_s) {
  ValidateOrcaParams(params);
  Require(std::isfinite(time_step_s) && time_step_s > 0.0, "orca time_step_s", time_step_s,
          "must be finite and positive");
  for (std::size_t i = 0; i < agents.size(); ++i) ValidateOrcaAgent(agents[i], i);
  const double inv_horizon = 1.0 / params.time_horizon_s;
  const double inv_step = 1.0 / time_step_s;
  std::vector<Eigen::Vector2d> velocities(agents.size());
  std::vector<OrcaLine> lines;
  std::vector<std::pair<double, std::size_t>> neighbors;
  for (std::size_t i = 0; i < agents.size(); ++i) {
    const OrcaAgent& self = agents[i];
    const double radius = self.radius + params.safety_margin_m;
    lines.clear();
    obstacles.AppendLines(self, radius, params.time_horizon_obst_s, &lines);
    const std::size_t obstacle_lines = lines.size();
    NearestNeighbors(agents, i, params, &neighbors);
    for (const auto& [dist_sq, j] : neighbors) {
      const OrcaAgent& other = agents[j];
      const VelocityObstacleExit exit = ExitVelocityObstacle(
          other.position - self.position, self.velocity - other.velocity,
          radius + other.radius + params.safety_margin_m, inv_horizon, inv_step);
      // Reciprocity: each of the two takes half of the change.
      lines.push_back({self.velocity + 0.5 * exit.u, exit.direction});
    }
    velocities[i] =
        SolveOrcaProgram(lines, obstacle_lines, self.max_speed, self.preferred_velocity);
  }
  return velocities;
}

void OrcaStep(const OrcaObstacles& obstacles, const OrcaParams& params, double time_step_s,
              std::vector<OrcaAgent>* agents) {
  const std::vector<Eigen::Vector2d> velocities =
      OrcaVelocities(*agents, obstacles, params, time_step_s);
  for (std::size_t i = 0; i < agents->size(); ++i) {
    (*agents)[i].velocity = velocities[i];
    (*agents)[i].position += velocities[i] * time_step_s;
  }
}

}  // namespace socnav::sim
