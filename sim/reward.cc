#include "sim/reward.h"

namespace socnav::sim {
namespace {

// weight · (1 − d/limit) when d ≤ limit (a penalty growing linearly as d shrinks), else 0.
double Ramp(double weight, double d, double limit) {
  if (limit <= 0.0 || d > limit) return 0.0;
  return weight * (1.0 - d / limit);
}

}  // namespace

RewardTerms ComputeReward(const config::RewardConfig& cfg, const RewardInputs& in) {
  const double r = cfg.robot_radius_m();
  RewardTerms t;
  // The paper prints w1·(‖p^t − p*‖ − ‖p^{t−1} − p*‖), which with w1 > 0 would reward moving
  // away; like the seed's code (and DESIGN.md §5) we reward progress, w1·(previous − current).
  t.goal = in.arrived ? cfg.r_arrival() : cfg.w1() * (in.prev_goal_distance - in.goal_distance);
  t.collision =
      in.collided ? cfg.r_collision() : Ramp(cfg.w2(), in.min_laser_m, r + cfg.obstacle_margin_m());
  t.social = Ramp(cfg.w3(), in.nearest_dynamic_m, r + cfg.social_margin_m());
  return t;
}

}  // namespace socnav::sim
