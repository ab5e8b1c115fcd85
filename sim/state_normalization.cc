#include "sim/state_normalization.h"

#include <algorithm>
#include <cmath>

namespace socnav::sim {

std::array<float, 2> NormalizeVelocity(const Velocity& vel, const VelocityLimits& limits) {
  const double v = limits.max_v > 0 ? vel.v / limits.max_v : 0.0;
  const double w = limits.max_w > 0 ? (vel.w + limits.max_w) / (2.0 * limits.max_w) : 0.5;
  return {static_cast<float>(std::clamp(v, 0.0, 1.0)), static_cast<float>(std::clamp(w, 0.0, 1.0))};
}

std::array<float, 2> NormalizeGoal(const Vec2& goal_local) {
  const double distance = std::hypot(goal_local.x, goal_local.y);
  const double bearing = std::atan2(goal_local.y, goal_local.x);
  return {static_cast<float>(std::min(distance / kGoalNormDistance, 1.0)),
          static_cast<float>(std::clamp((bearing + M_PI) / (2.0 * M_PI), 0.0, 1.0))};
}

Velocity DenormalizeVelocity(const std::array<float, 2>& normalized, const VelocityLimits& limits) {
  return {normalized[0] * limits.max_v, normalized[1] * 2.0 * limits.max_w - limits.max_w};
}

Vec2 DenormalizeGoal(const std::array<float, 2>& normalized) {
  const double distance = normalized[0] * kGoalNormDistance;
  const double bearing = normalized[1] * 2.0 * M_PI - M_PI;
  return {distance * std::cos(bearing), distance * std::sin(bearing)};
}

}  // namespace socnav::sim
