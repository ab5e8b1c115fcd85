#include "sim/kinematics.h"

#include <algorithm>
#include <cmath>

namespace socnav::sim {

VelocityLimits LimitsFromConfig(const config::SimConfig& sim) {
  return {sim.max_v(), sim.max_w(), sim.max_dv(), sim.max_dw()};
}

Velocity ApplyLimits(const Velocity& current, const Velocity& command,
                     const VelocityLimits& limits) {
  Velocity out;
  out.v = std::clamp(command.v, current.v - limits.max_dv, current.v + limits.max_dv);
  out.w = std::clamp(command.w, current.w - limits.max_dw, current.w + limits.max_dw);
  out.v = std::clamp(out.v, 0.0, limits.max_v);
  out.w = std::clamp(out.w, -limits.max_w, limits.max_w);
  return out;
}

Pose2 IntegrateUnicycle(const Pose2& pose, const Velocity& vel, double dt) {
  const double dtheta = vel.w * dt;
  Pose2 out;
  if (std::abs(dtheta) < 1e-9) {
    out.x = pose.x + vel.v * dt * std::cos(pose.yaw);
    out.y = pose.y + vel.v * dt * std::sin(pose.yaw);
  } else {
    const double r = vel.v / vel.w;
    out.x = pose.x + r * (std::sin(pose.yaw + dtheta) - std::sin(pose.yaw));
    out.y = pose.y - r * (std::cos(pose.yaw + dtheta) - std::cos(pose.yaw));
  }
  out.yaw = WrapAngle(pose.yaw + dtheta);
  return out;
}

Velocity ActionToCommand(double a0, double a1, const VelocityLimits& limits) {
  a0 = std::clamp(a0, -1.0, 1.0);
  a1 = std::clamp(a1, -1.0, 1.0);
  return {(a0 + 1.0) * 0.5 * limits.max_v, a1 * limits.max_w};
}

}  // namespace socnav::sim
