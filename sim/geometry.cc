#include "sim/geometry.h"

namespace socnav::sim {

double WrapAngle(double angle) {
  const double two_pi = 2.0 * M_PI;
  double a = std::fmod(angle + M_PI, two_pi);
  if (a < 0.0) a += two_pi;
  return a - M_PI;
}

Vec2 ToLocal(const Pose2& frame, const Vec2& p) {
  const double dx = p.x - frame.x;
  const double dy = p.y - frame.y;
  const double c = std::cos(frame.yaw);
  const double s = std::sin(frame.yaw);
  return {c * dx + s * dy, -s * dx + c * dy};
}

Vec2 ToWorld(const Pose2& frame, const Vec2& p) {
  const double c = std::cos(frame.yaw);
  const double s = std::sin(frame.yaw);
  return {frame.x + c * p.x - s * p.y, frame.y + s * p.x + c * p.y};
}

Pose2 RelativePose(const Pose2& a, const Pose2& b) {
  const Vec2 p = ToLocal(a, {b.x, b.y});
  return {p.x, p.y, WrapAngle(b.yaw - a.yaw)};
}

}  // namespace socnav::sim
