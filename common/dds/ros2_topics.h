#pragma once
// ROS 2's wire types (idl/ros2.idl) under C++ names, their topic descriptors, and ROS 2 topic
// names as rmw_cyclonedds_cpp maps them onto DDS topics. These types have no default topic
// name: a ROS topic's name comes from the robot's config (Ros2TopicName).

#include <dds/dds.h>

#include <string>

#include "common/dds/wire_types.h"
#include "idl/ros2.h"

namespace socnav::wire::ros2 {

using Time = builtin_interfaces_msg_dds__Time_;
using Header = std_msgs_msg_dds__Header_;
using Quaternion = geometry_msgs_msg_dds__Quaternion_;
using Twist = geometry_msgs_msg_dds__Twist_;
using PoseStamped = geometry_msgs_msg_dds__PoseStamped_;
using LaserScan = sensor_msgs_msg_dds__LaserScan_;
using Odometry = nav_msgs_msg_dds__Odometry_;

}  // namespace socnav::wire::ros2

namespace socnav::common::dds {

#define SOCNAV_ROS2_TOPIC(type, desc)                                   \
  template <>                                                           \
  struct TopicTraits<type> {                                            \
    static const dds_topic_descriptor_t* Descriptor() { return &desc; } \
  }

SOCNAV_ROS2_TOPIC(wire::ros2::Twist, geometry_msgs_msg_dds__Twist__desc);
SOCNAV_ROS2_TOPIC(wire::ros2::PoseStamped, geometry_msgs_msg_dds__PoseStamped__desc);
SOCNAV_ROS2_TOPIC(wire::ros2::LaserScan, sensor_msgs_msg_dds__LaserScan__desc);
SOCNAV_ROS2_TOPIC(wire::ros2::Odometry, nav_msgs_msg_dds__Odometry__desc);

#undef SOCNAV_ROS2_TOPIC

// The DDS topic of ROS 2 topic `topic` in namespace `node_namespace`: "rt" + the fully qualified
// name ("scan" in "/robot1": "rt/robot1/scan"; an absolute "/scan" ignores the namespace; an
// empty namespace or "/" is the root). Throws std::invalid_argument on a name ROS 2 rejects
// (empty, characters other than letters, digits, '_' and '/', an empty or digit-led token, or a
// private "~" name).
std::string Ros2TopicName(const std::string& node_namespace, const std::string& topic);

}  // namespace socnav::common::dds
