#pragma once
// The paper's reward R = R_g + R_c + R_s, per agent per step, with each term kept for logging.

#include "idl/config.pb.h"

namespace socnav::sim {

struct RewardInputs {
  double prev_goal_distance = 0.0;  // ||p^{t-1} - p*||
  double goal_distance = 0.0;       // ||p^t - p*||
  bool arrived = false;
  bool collided = false;
  double min_laser_m = 1e9;          // d: the smallest laser reading this step
  double nearest_dynamic_m = 1e9;    // d_ped: nearest dynamic obstacle (+inf when none)
};

struct RewardTerms {
  double goal = 0.0;       // R_g
  double collision = 0.0;  // R_c
  double social = 0.0;     // R_s
  double total() const { return goal + collision + social; }
};

// R_g = r_arrival if arrived, else w1 · (prev_goal_distance − goal_distance) (progress);
// R_c = r_collision if collided, else w2 · (1 − d/(r + obstacle_margin)) when d ≤ r + margin;
// R_s = w3 · (1 − d_ped/(r + social_margin)) when d_ped ≤ r + social_margin, else 0.
RewardTerms ComputeReward(const config::RewardConfig& cfg, const RewardInputs& in);

}  // namespace socnav::sim
