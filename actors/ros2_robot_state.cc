#include "actors/ros2_robot_state.h"

#include <spdlog/spdlog.h>

#include <utility>

namespace socnav::actors {
namespace {

// The velocity limits per control tick: sim.max_dv and max_dw hold per sim.step_s.
sim::VelocityLimits TickLimits(const config::Config& cfg) {
  sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  const double steps_per_tick = 1.0 / (cfg.robot().rate_hz() * cfg.sim().step_s());
  limits.max_dv *= steps_per_tick;
  limits.max_dw *= steps_per_tick;
  return limits;
}

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

Ros2RobotState::Ros2RobotState(const config::Config& cfg, Clock::time_point start)
    : limits_(TickLimits(cfg)),
      stale_after_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(cfg.robot().ros2().stale_after_s()))),
      tolerance_m_(cfg.robot().ros2().goal_tolerance_m()),
      scan_(cfg.laser().beams(), static_cast<float>(cfg.laser().range_max_m())),
      scan_at_(start),
      odom_at_(start) {
  const config::Ros2DriverConfig& ros2 = cfg.robot().ros2();
  if (ros2.has_goal_x_m() && ros2.has_goal_y_m())
    goal_ = sim::Vec2{ros2.goal_x_m(), ros2.goal_y_m()};
}

void Ros2RobotState::OnScan(sim::Scan scan, Clock::time_point received) {
  scan_ = std::move(scan);
  scan_at_ = received;
  has_scan_ = true;
}

void Ros2RobotState::OnOdometry(const sim::Pose2& pose, const sim::Velocity& velocity,
                                Clock::time_point received) {
  pose_ = pose;
  velocity_ = velocity;
  odom_at_ = received;
  has_odometry_ = true;
}

void Ros2RobotState::SetGoal(const sim::Vec2& goal) { goal_ = goal; }

void Ros2RobotState::ClearGoal() { goal_.reset(); }

RobotSensors Ros2RobotState::Sensors() const {
  return {scan_, pose_, velocity_, goal_ ? sim::ToLocal(pose_, *goal_) : sim::Vec2{}};
}

bool Ros2RobotState::Arrived() const {
  return has_odometry_ && goal_ && sim::Distance({pose_.x, pose_.y}, *goal_) < tolerance_m_;
}

sim::Velocity Ros2RobotState::Command(const sim::Velocity& command, Clock::time_point now) {
  const bool stale = Stale(now);
  if (stale || !has_scan_ || !has_odometry_ || !goal_ || Arrived()) {
    last_sent_ = {};
  } else {
    last_sent_ = sim::ApplyLimits(last_sent_, command, limits_);
  }
  return last_sent_;
}

bool Ros2RobotState::Stale(Clock::time_point now) {
  const Clock::duration scan_age = now - scan_at_;
  const Clock::duration odom_age = now - odom_at_;
  const bool scan_stale = scan_age > stale_after_;
  const bool stale = scan_stale || odom_age > stale_after_;
  if (stale && !stale_) {
    ++stale_periods_;
    spdlog::warn("robot: no fresh {} for {:.1f} s: stopping", scan_stale ? "scan" : "odometry",
                 Seconds(scan_stale ? scan_age : odom_age));
  } else if (!stale && stale_) {
    spdlog::info("robot: fresh scan and odometry again: driving on");
  }
  stale_ = stale;
  return stale;
}

}  // namespace socnav::actors
