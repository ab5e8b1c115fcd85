#include "sim/reward.h"

#include <gtest/gtest.h>

namespace socnav::sim {
namespace {

// Defaults: r = 0.25, w1 = 7, w2 = -0.5, w3 = -0.25, r_arrival = 20, r_collision = -20,
// obstacle limit r + 1.0 = 1.25 m, social limit r + 1.25 = 1.5 m.
const config::RewardConfig kDefaults;

RewardInputs FarFromEverything(double prev, double now) {
  RewardInputs in;
  in.prev_goal_distance = prev;
  in.goal_distance = now;
  in.min_laser_m = 4.0;
  in.nearest_dynamic_m = 1e9;
  return in;
}

TEST(Reward, ArrivalPaysTheArrivalReward) {
  RewardInputs in = FarFromEverything(0.55, 0.45);
  in.arrived = true;
  const RewardTerms t = ComputeReward(kDefaults, in);
  EXPECT_DOUBLE_EQ(t.goal, 20.0);
  EXPECT_DOUBLE_EQ(t.collision, 0.0);
  EXPECT_DOUBLE_EQ(t.social, 0.0);
  EXPECT_DOUBLE_EQ(t.total(), 20.0);
}

TEST(Reward, ProgressIsRewardedAndRetreatPenalized) {
  // 0.1 m closer: 7 · 0.1.
  EXPECT_NEAR(ComputeReward(kDefaults, FarFromEverything(3.0, 2.9)).goal, 0.7, 1e-12);
  // 0.05 m farther: 7 · (−0.05).
  EXPECT_NEAR(ComputeReward(kDefaults, FarFromEverything(2.0, 2.05)).goal, -0.35, 1e-12);
  EXPECT_DOUBLE_EQ(ComputeReward(kDefaults, FarFromEverything(2.0, 2.0)).goal, 0.0);
}

TEST(Reward, CollisionPaysTheCollisionPenalty) {
  RewardInputs in = FarFromEverything(3.0, 2.9);
  in.collided = true;
  in.min_laser_m = 0.1;
  const RewardTerms t = ComputeReward(kDefaults, in);
  EXPECT_DOUBLE_EQ(t.collision, -20.0);
  EXPECT_NEAR(t.goal, 0.7, 1e-12);
  EXPECT_NEAR(t.total(), -19.3, 1e-12);
}

TEST(Reward, NearObstaclePenaltyGrowsInsideTheMargin) {
  RewardInputs in = FarFromEverything(1.0, 1.0);
  in.min_laser_m = 0.5;  // −0.5 · (1 − 0.5/1.25) = −0.3
  EXPECT_NEAR(ComputeReward(kDefaults, in).collision, -0.3, 1e-12);
  in.min_laser_m = 0.0;  // touching: the full w2
  EXPECT_NEAR(ComputeReward(kDefaults, in).collision, -0.5, 1e-12);
  in.min_laser_m = 1.25;  // exactly at r + 1.0: zero
  EXPECT_NEAR(ComputeReward(kDefaults, in).collision, 0.0, 1e-12);
  in.min_laser_m = 2.0;  // beyond the margin
  EXPECT_DOUBLE_EQ(ComputeReward(kDefaults, in).collision, 0.0);
}

TEST(Reward, SocialPenaltyOnlyWithinTheSocialMargin) {
  RewardInputs in = FarFromEverything(1.0, 1.0);
  in.nearest_dynamic_m = 0.75;  // −0.25 · (1 − 0.75/1.5) = −0.125
  EXPECT_NEAR(ComputeReward(kDefaults, in).social, -0.125, 1e-12);
  in.nearest_dynamic_m = 1.5;  // exactly at r + 1.25
  EXPECT_NEAR(ComputeReward(kDefaults, in).social, 0.0, 1e-12);
  in.nearest_dynamic_m = 3.0;
  EXPECT_DOUBLE_EQ(ComputeReward(kDefaults, in).social, 0.0);
  in.nearest_dynamic_m = 1e9;  // no dynamic obstacle
  EXPECT_DOUBLE_EQ(ComputeReward(kDefaults, in).social, 0.0);
}

TEST(Reward, TotalIsTheSumOfTheTerms) {
  RewardInputs in;
  in.prev_goal_distance = 5.0;
  in.goal_distance = 4.96;     // 7 · 0.04 = 0.28
  in.min_laser_m = 1.0;        // −0.5 · (1 − 1/1.25) = −0.1
  in.nearest_dynamic_m = 1.2;  // −0.25 · (1 − 1.2/1.5) = −0.05
  const RewardTerms t = ComputeReward(kDefaults, in);
  EXPECT_NEAR(t.goal, 0.28, 1e-12);
  EXPECT_NEAR(t.collision, -0.1, 1e-12);
  EXPECT_NEAR(t.social, -0.05, 1e-12);
  EXPECT_NEAR(t.total(), 0.13, 1e-12);
  EXPECT_DOUBLE_EQ(t.total(), t.goal + t.collision + t.social);
}

TEST(Reward, ConfiguredWeightsAndMarginsAreUsed) {
  config::RewardConfig cfg;
  cfg.set_robot_radius_m(0.5);
  cfg.set_w1(2.0);
  cfg.set_w2(-1.0);
  cfg.set_w3(-2.0);
  cfg.set_obstacle_margin_m(0.5);  // limit 1.0
  cfg.set_social_margin_m(1.5);    // limit 2.0
  RewardInputs in;
  in.prev_goal_distance = 1.0;
  in.goal_distance = 0.75;
  in.min_laser_m = 0.25;
  in.nearest_dynamic_m = 1.0;
  const RewardTerms t = ComputeReward(cfg, in);
  EXPECT_NEAR(t.goal, 0.5, 1e-12);
  EXPECT_NEAR(t.collision, -0.75, 1e-12);
  EXPECT_NEAR(t.social, -1.0, 1e-12);
}

}  // namespace
}  // namespace socnav::sim
