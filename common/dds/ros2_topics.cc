#include "common/dds/ros2_topics.h"

#include <fmt/format.h>

#include <cctype>
#include <stdexcept>

namespace socnav::common::dds {
namespace {

// Throws unless `name` is a fully qualified ROS 2 name: "/" and tokens of letters, digits and
// '_', none empty or starting with a digit.
void CheckFullyQualified(const std::string& name) {
  std::size_t token_start = 1;
  for (std::size_t i = 1; i <= name.size(); ++i) {
    if (i < name.size() && name[i] != '/') {
      const auto c = static_cast<unsigned char>(name[i]);
      if (!std::isalnum(c) && c != '_') {
        throw std::invalid_argument(
            fmt::format("ROS 2 topic {}: '{}' is not a letter, digit, '_' or '/'", name, name[i]));
      }
      if (i == token_start && std::isdigit(c)) {
        throw std::invalid_argument(
            fmt::format("ROS 2 topic {}: a name part may not start with a digit", name));
      }
      continue;
    }
    if (i == token_start) {
      throw std::invalid_argument(fmt::format("ROS 2 topic {}: empty name part", name));
    }
    token_start = i + 1;
  }
}

}  // namespace

std::string Ros2TopicName(const std::string& node_namespace, const std::string& topic) {
  if (topic.empty()) throw std::invalid_argument("ROS 2 topic name is empty");
  if (topic[0] == '~') {
    throw std::invalid_argument(
        fmt::format("ROS 2 topic {}: private names are not supported", topic));
  }
  std::string full = topic;
  if (topic[0] != '/') {
    const bool root = node_namespace.empty() || node_namespace == "/";
    const std::string ns =
        root ? "" : (node_namespace[0] == '/' ? node_namespace : "/" + node_namespace);
    full = ns + "/" + topic;
  }
  CheckFullyQualified(full);
  return "rt" + full;
}

}  // namespace socnav::common::dds
