#pragma once
// Planar geometry shared by the simulator, the encoders and the world model.

#include <cmath>

namespace socnav::sim {

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

// A planar pose: position in metres, heading in radians (counter-clockwise from +x).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

// Wraps an angle into [-pi, pi).
double WrapAngle(double angle);

// Expresses the world point `p` in the frame of `frame` (x forward, y to the left).
Vec2 ToLocal(const Pose2& frame, const Vec2& p);

// Expresses the point `p`, given in the frame of `frame`, in world coordinates.
Vec2 ToWorld(const Pose2& frame, const Vec2& p);

// The pose `b` expressed in the frame of `a` (a⁻¹ ∘ b).
Pose2 RelativePose(const Pose2& a, const Pose2& b);

// Euclidean distance between two points.
inline double Distance(const Vec2& a, const Vec2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace socnav::sim
