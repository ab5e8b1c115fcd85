#pragma once
// What the ROS 2 driver knows of its robot, DDS-free: the newest scan (on the policy's laser) and
// odometry, each with the steady time it arrived, and the goal in the odometry frame; and the
// twist it sends for a command: the command within the velocity limits, or zero before the first
// scan and odometry, while either is older than robot.ros2.stale_after_s (said once per stale
// period in the log), while there is no goal, and once the goal is within
// robot.ros2.goal_tolerance_m.

#include <chrono>
#include <cstdint>
#include <optional>

#include "actors/robot_driver.h"
#include "idl/config.pb.h"
#include "sim/geometry.h"
#include "sim/kinematics.h"

namespace socnav::actors {

class Ros2RobotState {
 public:
  using Clock = std::chrono::steady_clock;

  // For cfg's laser, velocity limits, control rate and robot.ros2 (the goal it gives, if any),
  // with nothing received yet: the robot stands until a scan and odometry have come, and counts
  // them as stale from stale_after_s after `start`.
  Ros2RobotState(const config::Config& cfg, Clock::time_point start);

  // The newest scan (laser.beams readings), arrived at `received`.
  void OnScan(sim::Scan scan, Clock::time_point received);
  // The newest odometry pose and measured velocity, arrived at `received`.
  void OnOdometry(const sim::Pose2& pose, const sim::Velocity& velocity,
                  Clock::time_point received);
  // Heads for `goal` (odometry frame, m) from now on.
  void SetGoal(const sim::Vec2& goal);
  // Forgets the goal: the robot stands until the next SetGoal.
  void ClearGoal();

  // The newest readings; the goal in the robot frame ((0, 0) without a goal), every beam
  // range_max_m before the first scan.
  RobotSensors Sensors() const;
  // Whether odometry has put the robot within goal_tolerance_m of its goal.
  bool Arrived() const;
  // The twist to send at `now` for `command`: zero before the first scan and odometry, while
  // either is stale, without a goal and once arrived;
  // otherwise the command within the velocity limits, its change since the last twist sent
  // bounded by sim.max_dv and max_dw per sim.step_s.
  sim::Velocity Command(const sim::Velocity& command, Clock::time_point now);

  // How many stale periods have begun (each stopped the robot once).
  uint64_t stale_periods() const { return stale_periods_; }
  bool has_goal() const { return goal_.has_value(); }

 private:
  // Whether the scan or the odometry is stale at `now`; logs when a stale period begins or ends.
  bool Stale(Clock::time_point now);

  sim::VelocityLimits limits_;  // per control tick
  Clock::duration stale_after_;
  double tolerance_m_;
  sim::Scan scan_;
  Clock::time_point scan_at_;
  sim::Pose2 pose_;
  sim::Velocity velocity_;
  Clock::time_point odom_at_;
  bool has_scan_ = false;
  bool has_odometry_ = false;
  std::optional<sim::Vec2> goal_;
  sim::Velocity last_sent_;
  bool stale_ = false;
  uint64_t stale_periods_ = 0;
};

}  // namespace socnav::actors
