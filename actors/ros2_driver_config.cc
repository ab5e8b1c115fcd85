#include "actors/ros2_driver_config.h"

#include <fmt/format.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "common/dds/ros2_topics.h"

namespace socnav::actors {
namespace {

constexpr unsigned long kMaxDomainId = 232;  // Cyclone's highest (its ports fit in 16 bits)

}  // namespace

uint32_t Ros2DomainId(const config::Config& cfg, const char* ros_domain_id_env) {
  if (ros_domain_id_env == nullptr || *ros_domain_id_env == '\0') {
    return cfg.robot().ros2().domain_id();
  }
  const std::string text = ros_domain_id_env;
  const bool digits = text.find_first_not_of("0123456789") == std::string::npos;
  const unsigned long id = digits ? std::strtoul(text.c_str(), nullptr, 10) : 0;
  if (!digits || id > kMaxDomainId) {
    throw std::invalid_argument(fmt::format(
        "ROS_DOMAIN_ID={}: not a ROS 2 domain id (a whole number from 0 to {}); unset it to use "
        "robot.ros2.domain_id",
        text, kMaxDomainId));
  }
  return static_cast<uint32_t>(id);
}

void CheckRos2Domain(const config::Config& cfg, uint32_t ros_domain_id) {
  if (ros_domain_id == cfg.dds().domain_id() && !cfg.dds().security().directory().empty()) {
    throw std::invalid_argument(fmt::format(
        "the ROS 2 domain {} is socnav's, which runs under dds.security; a ROS 2 robot speaks "
        "without it: give robot.ros2.domain_id (or ROS_DOMAIN_ID) another id",
        ros_domain_id));
  }
}

void CheckRos2DriverConfig(const config::Config& cfg, config::RobotConfig::Driver driver,
                           const char* ros_domain_id_env) {
  const config::Ros2DriverConfig& ros2 = cfg.robot().ros2();
  if (ros2.has_goal_x_m() != ros2.has_goal_y_m()) {
    throw std::invalid_argument(
        fmt::format("robot.ros2.{}: set without robot.ros2.{} (give both or neither)",
                    ros2.has_goal_x_m() ? "goal_x_m" : "goal_y_m",
                    ros2.has_goal_x_m() ? "goal_y_m" : "goal_x_m"));
  }
  if (driver != config::RobotConfig::ROS2) return;
  for (const std::string* topic :
       {&ros2.scan_topic(), &ros2.odom_topic(), &ros2.cmd_vel_topic(), &ros2.goal_topic()}) {
    try {
      common::dds::Ros2TopicName(ros2.node_namespace(), *topic);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(
          fmt::format("robot.ros2: {} (node_namespace \"{}\")", e.what(), ros2.node_namespace()));
    }
  }
  CheckRos2Domain(cfg, Ros2DomainId(cfg, ros_domain_id_env));
}

}  // namespace socnav::actors
