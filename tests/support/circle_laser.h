#pragma once
// An analytic 2D laser over circles, the ground truth that encoder tests and benchmarks draw
// scans from without a physics world.

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/encoders.h"

namespace socnav::sim::test_support {

struct Circle {
  Vec2 centre;
  double radius = 0.0;
};

// The nearest hit of each beam of `laser` at `pose` on any circle, clipped to the laser's range
// (range_max for no return).
inline Scan CastScan(const config::LaserConfig& laser, const Pose2& pose,
                     const std::vector<Circle>& circles) {
  const std::vector<double> angles = BeamAngles(laser);
  Scan scan(angles.size());
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double dx = std::cos(pose.yaw + angles[i]);
    const double dy = std::sin(pose.yaw + angles[i]);
    double best = laser.range_max_m();
    for (const Circle& c : circles) {
      const double ox = pose.x - c.centre.x;
      const double oy = pose.y - c.centre.y;
      const double b = ox * dx + oy * dy;
      const double disc = b * b - (ox * ox + oy * oy - c.radius * c.radius);
      if (disc < 0.0) continue;
      const double t = -b - std::sqrt(disc);
      if (t > 0.0) best = std::min(best, t);
    }
    scan[i] = static_cast<float>(std::clamp(best, laser.range_min_m(), laser.range_max_m()));
  }
  return scan;
}

}  // namespace socnav::sim::test_support
