#pragma once
// The 2-D linear program at the heart of ORCA (van den Berg et al. 2011, §5.2): the velocity
// inside a speed disc that keeps to a set of half-planes and lies nearest a preferred one.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

namespace socnav::sim {

// A half-plane of permitted velocities: those on the left of the directed line through `point`
// along the unit vector `direction`.
struct OrcaLine {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();
};

// Tolerance of the program's parallel-line and coverage tests.
constexpr double kOrcaEpsilon = 1e-9;

// The velocity of speed at most `max_speed` nearest `preferred` on every line's permitted side.
// When no such velocity exists, the first `hard_lines` lines (the obstacles') are kept and the
// largest violation of the others is made as small as it can be.
Eigen::Vector2d SolveOrcaProgram(const std::vector<OrcaLine>& lines, std::size_t hard_lines,
                                 double max_speed, const Eigen::Vector2d& preferred);

}  // namespace socnav::sim
