#include "sim/scripted_policy.h"

#include <algorithm>
#include <cmath>

namespace socnav::sim {

Velocity RandomCommand(std::mt19937_64& rng, const VelocityLimits& limits) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double a0 = unit(rng);
  const double a1 = unit(rng);
  return ActionToCommand(a0, a1, limits);
}

Velocity GoalSeekingCommand(const AgentObservation& obs, const config::LaserConfig& laser,
                            const VelocityLimits& limits) {
  constexpr double kCaution = 0.8;  // m: obstacles nearer than this ahead slow the agent down
  const double heading_error = std::atan2(obs.goal_local.y, obs.goal_local.x);
  const std::vector<double> angles = BeamAngles(laser);
  double nearest_ahead = laser.range_max_m();
  double left_clearance = 0.0;
  double right_clearance = 0.0;
  for (std::size_t i = 0; i < obs.scan.size(); ++i) {
    const double range = obs.scan[i];
    if (std::abs(angles[i]) < 0.5) nearest_ahead = std::min(nearest_ahead, range);
    (angles[i] > 0 ? left_clearance : right_clearance) += range;
  }
  double w = 2.0 * heading_error;
  double v = limits.max_v * std::max(0.0, std::cos(heading_error));
  if (nearest_ahead < kCaution) {
    v *= nearest_ahead / kCaution * 0.5;
    w += left_clearance >= right_clearance ? limits.max_w : -limits.max_w;
  }
  return {std::clamp(v, 0.0, limits.max_v), std::clamp(w, -limits.max_w, limits.max_w)};
}

}  // namespace socnav::sim
