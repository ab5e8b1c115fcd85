#include "actors/ros2_driver.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <exception>
#include <optional>
#include <string>
#include <utility>

#include "actors/ros2_driver_config.h"
#include "common/dds/open_domain.h"
#include "common/dds/qos.h"

namespace socnav::actors {
namespace {

using Clock = Ros2RobotState::Clock;

// Samples taken per read: more than a keep-last-5 reader holds.
constexpr uint32_t kTakeMax = 8;

// A domain of its own for ROS 2 domain `id`, or null when it is `socnav_domain`'s id.
std::unique_ptr<common::dds::Domain> OpenRos2Domain(const config::Config& cfg, uint32_t id,
                                                    const common::dds::Domain& socnav_domain) {
  CheckRos2Domain(cfg, id);
  if (id == socnav_domain.id()) return nullptr;
  config::DdsConfig ros2 = cfg.dds();
  ros2.set_domain_id(id);
  ros2.clear_security();
  return common::dds::OpenDomain(ros2);
}

std::string TopicName(const config::Config& cfg, const std::string& topic) {
  return common::dds::Ros2TopicName(cfg.robot().ros2().node_namespace(), topic);
}

// The heading (rad) of a planar rotation given as a quaternion.
double Yaw(const wire::ros2::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

}  // namespace

Ros2RobotDriver::Ros2RobotDriver(const config::Config& cfg, uint32_t ros_domain_id,
                                 const common::dds::Domain& socnav_domain)
    : own_domain_(OpenRos2Domain(cfg, ros_domain_id, socnav_domain)),
      participant_(own_domain_ ? *own_domain_ : socnav_domain),
      scan_topic_(participant_, TopicName(cfg, cfg.robot().ros2().scan_topic())),
      odom_topic_(participant_, TopicName(cfg, cfg.robot().ros2().odom_topic())),
      goal_topic_(participant_, TopicName(cfg, cfg.robot().ros2().goal_topic())),
      cmd_vel_topic_(participant_, TopicName(cfg, cfg.robot().ros2().cmd_vel_topic())),
      scan_(participant_, scan_topic_, common::dds::qos::Ros2SensorData()),
      odom_(participant_, odom_topic_, common::dds::qos::Ros2SensorData()),
      goal_(participant_, goal_topic_, common::dds::qos::Ros2Reliable(1)),
      cmd_vel_(participant_, cmd_vel_topic_, common::dds::qos::Ros2Reliable(10)),
      resampler_(cfg.laser()),
      state_(cfg, Clock::now()) {
  spdlog::info("robot: ROS 2 on domain {}{}: {} and {} in, {} out, goals on {}{}", ros_domain_id,
               own_domain_ ? "" : " (socnav's domain)", scan_topic_.name(), odom_topic_.name(),
               cmd_vel_topic_.name(), goal_topic_.name(),
               state_.has_goal() ? " (until then robot.ros2.goal_x_m/goal_y_m)"
                                 : "; standing still until one arrives");
}

Ros2RobotDriver::~Ros2RobotDriver() {
  try {
    Send({});
  } catch (const std::exception& e) {
    spdlog::warn("robot: no last zero twist on {}: {}", cmd_vel_topic_.name(), e.what());
  }
}

RobotSensors Ros2RobotDriver::Read() {
  const Clock::time_point now = Clock::now();
  TakeScan(now);
  TakeOdometry(now);
  TakeGoal();
  return state_.Sensors();
}

void Ros2RobotDriver::Apply(const sim::Velocity& command) {
  Send(state_.Command(command, Clock::now()));
}

bool Ros2RobotDriver::EpisodeOver() const { return state_.Arrived(); }

void Ros2RobotDriver::Reset() {
  state_.ClearGoal();
  spdlog::info("robot: at the goal; standing still until the next one on {}", goal_topic_.name());
}

void Ros2RobotDriver::TakeScan(Clock::time_point now) {
  const auto loan = scan_.TakeLoan(kTakeMax);
  for (std::size_t i = loan.size(); i-- > 0;) {  // the newest first
    if (!loan.valid(i)) continue;
    const wire::ros2::LaserScan& s = loan[i];
    std::optional<sim::Scan> scan =
        resampler_.Resample({s.angle_min, s.angle_increment, s.range_min, s.range_max},
                            s.ranges._buffer, s.ranges._length);
    if (scan) {
      state_.OnScan(std::move(*scan), now);
    } else if (!warned_unusable_scan_) {
      warned_unusable_scan_ = true;
      spdlog::warn(
          "robot: unusable scans on {} dropped (this one: {} ranges, angle_min {}, "
          "angle_increment {}, range {}..{})",
          scan_topic_.name(), s.ranges._length, s.angle_min, s.angle_increment, s.range_min,
          s.range_max);
    }
    return;
  }
}

void Ros2RobotDriver::TakeOdometry(Clock::time_point now) {
  const auto loan = odom_.TakeLoan(kTakeMax);
  for (std::size_t i = loan.size(); i-- > 0;) {
    if (!loan.valid(i)) continue;
    const wire::ros2::Odometry& o = loan[i];
    state_.OnOdometry(
        {o.pose.pose.position.x, o.pose.pose.position.y, Yaw(o.pose.pose.orientation)},
        {o.twist.twist.linear.x, o.twist.twist.angular.z}, now);
    return;
  }
}

void Ros2RobotDriver::TakeGoal() {
  const auto loan = goal_.TakeLoan(kTakeMax);
  for (std::size_t i = loan.size(); i-- > 0;) {
    if (!loan.valid(i)) continue;
    const wire::ros2::PoseStamped& g = loan[i];
    state_.SetGoal({g.pose.position.x, g.pose.position.y});
    spdlog::info(
        "robot: heading for ({:.2f}, {:.2f}) m from {} (frame \"{}\", taken as the "
        "odometry frame)",
        g.pose.position.x, g.pose.position.y, goal_topic_.name(), g.header.frame_id);
    return;
  }
}

void Ros2RobotDriver::Send(const sim::Velocity& twist) {
  wire::ros2::Twist t{};
  t.linear.x = twist.v;
  t.angular.z = twist.w;
  cmd_vel_.Write(t);
}

}  // namespace socnav::actors
