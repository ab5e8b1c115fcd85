#include "sim/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/state_normalization.h"

namespace socnav::sim {
namespace {

TEST(Kinematics, LimitsClampChangePerStepAndRange) {
  const VelocityLimits lim{1.0, 1.5, 0.05, 0.1};
  Velocity v = ApplyLimits({0.0, 0.0}, {1.0, -1.5}, lim);
  EXPECT_DOUBLE_EQ(v.v, 0.05);
  EXPECT_DOUBLE_EQ(v.w, -0.1);
  v = ApplyLimits({0.98, 1.45}, {2.0, 3.0}, lim);
  EXPECT_DOUBLE_EQ(v.v, 1.0);
  EXPECT_DOUBLE_EQ(v.w, 1.5);
  v = ApplyLimits({0.02, 0.0}, {-1.0, 0.0}, lim);
  EXPECT_DOUBLE_EQ(v.v, 0.0);
}

TEST(Kinematics, StraightAndArcIntegration) {
  Pose2 p = IntegrateUnicycle({1.0, 2.0, M_PI / 2}, {1.0, 0.0}, 0.5);
  EXPECT_NEAR(p.x, 1.0, 1e-12);
  EXPECT_NEAR(p.y, 2.5, 1e-12);
  // A quarter circle of radius 1: v = 1, w = 1 for pi/2 seconds.
  p = IntegrateUnicycle({0.0, 0.0, 0.0}, {1.0, 1.0}, M_PI / 2);
  EXPECT_NEAR(p.x, 1.0, 1e-12);
  EXPECT_NEAR(p.y, 1.0, 1e-12);
  EXPECT_NEAR(p.yaw, M_PI / 2, 1e-12);
  // Turning on the spot does not move.
  p = IntegrateUnicycle({3.0, -1.0, 0.2}, {0.0, 1.5}, 0.1);
  EXPECT_NEAR(p.x, 3.0, 1e-12);
  EXPECT_NEAR(p.yaw, 0.35, 1e-12);
}

TEST(Kinematics, ActionMapping) {
  const VelocityLimits lim{1.0, 1.5, 0.05, 0.1};
  const Velocity c = ActionToCommand(-1.0, 1.0, lim);
  EXPECT_DOUBLE_EQ(c.v, 0.0);
  EXPECT_DOUBLE_EQ(c.w, 1.5);
  EXPECT_DOUBLE_EQ(ActionToCommand(1.0, 0.0, lim).v, 1.0);
}

TEST(Geometry, LocalWorldRoundTripAndWrap) {
  const Pose2 f{1.0, -2.0, 2.5};
  const Vec2 w = ToWorld(f, ToLocal(f, {4.0, 5.0}));
  EXPECT_NEAR(w.x, 4.0, 1e-12);
  EXPECT_NEAR(w.y, 5.0, 1e-12);
  const Vec2 ahead = ToLocal({0.0, 0.0, M_PI / 2}, {0.0, 3.0});
  EXPECT_NEAR(ahead.x, 3.0, 1e-12);
  EXPECT_NEAR(ahead.y, 0.0, 1e-12);
  EXPECT_NEAR(WrapAngle(3 * M_PI), -M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-0.5), -0.5, 1e-12);
}

TEST(StateNormalization, RangesAndRoundTrips) {
  const VelocityLimits lim{1.0, 1.5, 0.05, 0.1};
  const auto v = NormalizeVelocity({0.5, -1.5}, lim);
  EXPECT_FLOAT_EQ(v[0], 0.5f);
  EXPECT_FLOAT_EQ(v[1], 0.0f);
  const Velocity back = DenormalizeVelocity(NormalizeVelocity({0.3, 0.75}, lim), lim);
  EXPECT_NEAR(back.v, 0.3, 1e-6);
  EXPECT_NEAR(back.w, 0.75, 1e-6);
  const auto g = NormalizeGoal({0.0, 2.0});
  EXPECT_FLOAT_EQ(g[0], 0.2f);
  EXPECT_FLOAT_EQ(g[1], 0.75f);
  EXPECT_FLOAT_EQ(NormalizeGoal({100.0, 0.0})[0], 1.0f);
  const Vec2 goal = DenormalizeGoal(NormalizeGoal({3.0, -1.0}));
  EXPECT_NEAR(goal.x, 3.0, 1e-5);
  EXPECT_NEAR(goal.y, -1.0, 1e-5);
}

}  // namespace
}  // namespace socnav::sim
