#pragma once
// CrowdNav's circle-crossing set-up (crowd_sim/envs/crowd_sim.py, generate_circle_crossing_human),
// which the pedestrian tests and benchmarks walk their agents through.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace socnav::sim::test_support {

struct Crossing {
  Eigen::Vector2d start;
  Eigen::Vector2d goal;
};

// `humans` starts on a circle of `circle_radius` with uniform noise of ±0.5 m per axis (CrowdNav's
// ±v_pref/2 at 1 m/s), goals at the antipode; a draw is redrawn while its start lies closer than
// two body radii plus the 0.2 m discomfort distance to an earlier start or goal.
inline std::vector<Crossing> CircleCrossing(int humans, double body_radius, double circle_radius,
                                            std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double min_dist = 2.0 * body_radius + 0.2;
  std::vector<Crossing> out;
  while (static_cast<int>(out.size()) < humans) {
    const double angle = 2.0 * M_PI * uniform(rng);
    const double noise_x = uniform(rng) - 0.5;
    const double noise_y = uniform(rng) - 0.5;
    const Eigen::Vector2d start(circle_radius * std::cos(angle) + noise_x,
                                circle_radius * std::sin(angle) + noise_y);
    const bool clear = std::all_of(out.begin(), out.end(), [&](const Crossing& c) {
      return (start - c.start).norm() >= min_dist && (start - c.goal).norm() >= min_dist;
    });
    if (clear) out.push_back({start, -start});
  }
  return out;
}

}  // namespace socnav::sim::test_support
