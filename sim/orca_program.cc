#include "sim/orca_program.h"

#include <algorithm>
#include <cmath>

#include "sim/pedestrian_geometry.h"

namespace socnav::sim {
namespace {

// How far velocity `v` lies on the forbidden (right) side of `line`; negative when permitted.
double Violation(const OrcaLine& line, const Eigen::Vector2d& v) {
  return Cross(line.direction, line.point - v);
}

// The point of line `k`, inside the disc of `radius` and on the permitted side of lines 0..k-1,
// nearest `target` (or, with `along_direction`, farthest along the unit vector `target`).
// False, leaving `result` alone, when there is none.
bool OptimizeOnLine(const std::vector<OrcaLine>& lines, std::size_t k, double radius,
                    const Eigen::Vector2d& target, bool along_direction, Eigen::Vector2d* result) {
  const OrcaLine& line = lines[k];
  const double along = line.point.dot(line.direction);
  const double discriminant = along * along + radius * radius - line.point.squaredNorm();
  if (discriminant < 0.0) return false;
  const double half_chord = std::sqrt(discriminant);
  double t_left = -along - half_chord;
  double t_right = -along + half_chord;
  for (std::size_t i = 0; i < k; ++i) {
    const double denominator = Cross(line.direction, lines[i].direction);
    const double numerator = Cross(lines[i].direction, line.point - lines[i].point);
    if (std::abs(denominator) <= kOrcaEpsilon) {
      if (numerator < 0.0) return false;
      continue;
    }
    const double t = numerator / denominator;
    if (denominator >= 0.0) {
      t_right = std::min(t_right, t);
    } else {
      t_left = std::max(t_left, t);
    }
    if (t_left > t_right) return false;
  }
  double t;
  if (along_direction) {
    t = target.dot(line.direction) > 0.0 ? t_right : t_left;
  } else {
    t = std::clamp(line.direction.dot(target - line.point), t_left, t_right);
  }
  *result = line.point + t * line.direction;
  return true;
}

// Incremental program over `lines` in the disc of `radius` (nearest `target`, or farthest along
// the unit vector `target` with `along_direction`). Returns lines.size() on success, else the
// index of the first line that could not be met, `result` then holding the optimum before it.
std::size_t OptimizeInDisc(const std::vector<OrcaLine>& lines, double radius,
                           const Eigen::Vector2d& target, bool along_direction,
                           Eigen::Vector2d* result) {
  if (along_direction) {
    *result = target * radius;
  } else if (target.squaredNorm() > radius * radius) {
    *result = target.normalized() * radius;
  } else {
    *result = target;
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (Violation(lines[i], *result) > 0.0) {
      const Eigen::Vector2d before = *result;
      if (!OptimizeOnLine(lines, i, radius, target, along_direction, result)) {
        *result = before;
        return i;
      }
    }
  }
  return lines.size();
}

// From line `first_failed` on, moves `result` so that the largest violation of the soft lines
// (those after `hard_lines`) is smallest while the hard ones hold: a program in the space of
// the violation, one dimension up, solved as a sequence of 2-D programs.
void MinimizeViolation(const std::vector<OrcaLine>& lines, std::size_t hard_lines,
                       std::size_t first_failed, double radius, Eigen::Vector2d* result) {
  double violation = 0.0;
  for (std::size_t i = first_failed; i < lines.size(); ++i) {
    if (Violation(lines[i], *result) <= violation) continue;
    const OrcaLine& worst = lines[i];
    std::vector<OrcaLine> bisectors(lines.begin(), lines.begin() + hard_lines);
    for (std::size_t j = hard_lines; j < i; ++j) {
      OrcaLine bisector;
      const double determinant = Cross(worst.direction, lines[j].direction);
      if (std::abs(determinant) <= kOrcaEpsilon) {
        if (worst.direction.dot(lines[j].direction) > 0.0) continue;
        bisector.point = 0.5 * (worst.point + lines[j].point);
      } else {
        bisector.point =
            worst.point + (Cross(lines[j].direction, worst.point - lines[j].point) / determinant) *
                              worst.direction;
      }
      bisector.direction = (lines[j].direction - worst.direction).normalized();
      bisectors.push_back(bisector);
    }
    const Eigen::Vector2d before = *result;
    const Eigen::Vector2d into_permitted(-worst.direction.y(), worst.direction.x());
    if (OptimizeInDisc(bisectors, radius, into_permitted, true, result) < bisectors.size()) {
      *result = before;  // only rounding can fail here: the previous optimum stays
    }
    violation = Violation(worst, *result);
  }
}

}  // namespace

Eigen::Vector2d SolveOrcaProgram(const std::vector<OrcaLine>& lines, std::size_t hard_lines,
                                 double max_speed, const Eigen::Vector2d& preferred) {
  Eigen::Vector2d result;
  const std::size_t failed = OptimizeInDisc(lines, max_speed, preferred, false, &result);
  if (failed < lines.size()) MinimizeViolation(lines, hard_lines, failed, max_speed, &result);
  return result;
}

}  // namespace socnav::sim
