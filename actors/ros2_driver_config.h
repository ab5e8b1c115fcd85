#pragma once
// socnav-robot's checks of robot.ros2 and the ROS 2 domain it joins (ROS_DOMAIN_ID first, as
// every ROS 2 node does).

#include <cstdint>

#include "idl/config.pb.h"

namespace socnav::actors {

// The ROS 2 domain id: `ros_domain_id_env` (ROS_DOMAIN_ID's value; null or empty: unset) when
// set, else robot.ros2.domain_id; throws std::invalid_argument naming a ROS_DOMAIN_ID that is not
// a whole number from 0 to 232.
uint32_t Ros2DomainId(const config::Config& cfg, const char* ros_domain_id_env);

// Throws std::invalid_argument, saying what to change, when ROS 2 domain `ros_domain_id` is
// dds.domain_id under DDS Security (the ROS side never is, and a process has one domain per id).
void CheckRos2Domain(const config::Config& cfg, uint32_t ros_domain_id);

// Throws std::invalid_argument, saying what to change, unless robot.ros2.goal_x_m and goal_y_m
// are set together and, for `driver` ROS2, the ROS 2 domain id (Ros2DomainId) is valid, each
// topic of robot.ros2 maps to a DDS topic name, and a ROS 2 domain equal to dds.domain_id is not
// under DDS Security (the ROS side never is).
void CheckRos2DriverConfig(const config::Config& cfg, config::RobotConfig::Driver driver,
                           const char* ros_domain_id_env);

}  // namespace socnav::actors
