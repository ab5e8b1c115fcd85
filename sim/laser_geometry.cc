#include "sim/laser_geometry.h"

#include <cmath>

namespace socnav::sim {

std::vector<double> BeamAngles(const config::LaserConfig& laser) {
  const double lo = laser.fov_min_deg() * M_PI / 180.0;
  const double hi = laser.fov_max_deg() * M_PI / 180.0;
  const unsigned n = laser.beams();
  std::vector<double> angles(n);
  if (n == 1) {
    angles[0] = 0.5 * (lo + hi);
    return angles;
  }
  for (unsigned i = 0; i < n; ++i) angles[i] = lo + (hi - lo) * i / (n - 1);
  return angles;
}

}  // namespace socnav::sim
