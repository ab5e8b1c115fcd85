#pragma once
// A RobotDriver for a robot that speaks ROS 2, with no ROS install: ROS 2's own wire types and
// topic names over Cyclone DDS (what rmw_cyclonedds_cpp speaks). It reads sensor_msgs/LaserScan
// and nav_msgs/Odometry (SensorDataQoS) and geometry_msgs/PoseStamped goals (reliable, depth 1),
// and writes geometry_msgs/Twist velocity commands (reliable, depth 10), on the topics of
// robot.ros2 in its node_namespace ("rt/<namespace>/<topic>"). Scans are resampled onto the
// policy's laser (ScanResampler); what is sent follows Ros2RobotState: a zero twist while the
// scan or the odometry is stale, without a goal and at the goal, else the command within the
// velocity limits. The goal is robot.ros2.goal_x_m/goal_y_m until a PoseStamped arrives, taken in
// the odometry frame; reaching it ends the episode and the robot stands until the next goal.

#include <cstdint>
#include <memory>

#include "actors/robot_driver.h"
#include "actors/ros2_robot_state.h"
#include "actors/ros2_scan.h"
#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/dds/ros2_topics.h"
#include "common/dds/topic.h"
#include "common/dds/writer.h"
#include "idl/config.pb.h"

namespace socnav::actors {

class Ros2RobotDriver : public RobotDriver {
 public:
  // Joins ROS 2 domain `ros_domain_id` (see Ros2DomainId) with a participant of its own: on a
  // domain of its own made with the transport settings of cfg.dds() (interface, peers, receive
  // buffer) and never DDS Security, or on `socnav_domain` (which must then outlive this) when the
  // ids are equal, since a process can have one domain per id. Throws
  // common::dds::DomainStartupError when the domain cannot start, std::invalid_argument on a
  // topic name ROS 2 rejects or a domain CheckRos2Domain refuses, and common::dds::DdsError.
  Ros2RobotDriver(const config::Config& cfg, uint32_t ros_domain_id,
                  const common::dds::Domain& socnav_domain);
  // Sends a zero twist, so that the robot stops when the driver goes.
  ~Ros2RobotDriver() override;
  Ros2RobotDriver(const Ros2RobotDriver&) = delete;
  Ros2RobotDriver& operator=(const Ros2RobotDriver&) = delete;

  RobotSensors Read() override;
  void Apply(const sim::Velocity& command) override;
  bool EpisodeOver() const override;
  void Reset() override;

  // The robot's state as the driver sees it (for tests and inspection).
  const Ros2RobotState& state() const { return state_; }

 private:
  void TakeScan(Ros2RobotState::Clock::time_point now);
  void TakeOdometry(Ros2RobotState::Clock::time_point now);
  void TakeGoal();
  void Send(const sim::Velocity& twist);

  std::unique_ptr<common::dds::Domain> own_domain_;  // null: socnav_domain is the ROS 2 domain
  common::dds::Participant participant_;
  common::dds::Topic<wire::ros2::LaserScan> scan_topic_;
  common::dds::Topic<wire::ros2::Odometry> odom_topic_;
  common::dds::Topic<wire::ros2::PoseStamped> goal_topic_;
  common::dds::Topic<wire::ros2::Twist> cmd_vel_topic_;
  common::dds::Reader<wire::ros2::LaserScan> scan_;
  common::dds::Reader<wire::ros2::Odometry> odom_;
  common::dds::Reader<wire::ros2::PoseStamped> goal_;
  common::dds::Writer<wire::ros2::Twist> cmd_vel_;
  ScanResampler resampler_;
  Ros2RobotState state_;
  bool warned_unusable_scan_ = false;
};

}  // namespace socnav::actors
