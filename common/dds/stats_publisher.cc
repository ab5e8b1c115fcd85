#include "common/dds/stats_publisher.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "common/dds/dds_error.h"
#include "common/dds/qos.h"

namespace socnav::common::dds {

int64_t WallClockNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

StatsPublisher::StatsPublisher(const Participant& participant, std::string process,
                               std::string role)
    : topic_(participant),
      writer_(participant, topic_, qos::Stats()),
      process_(std::move(process)),
      role_(std::move(role)) {}

void StatsPublisher::Publish(const std::vector<StatEntry>& values) const {
  // The wire struct only borrows the strings and values; nothing here is freed by DDS.
  std::vector<wire::StatValue> wire_values(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    wire_values[i].name = const_cast<char*>(values[i].first.c_str());
    wire_values[i].value = values[i].second;
  }
  wire::Stats stats{};
  stats.process = const_cast<char*>(process_.c_str());
  stats.role = const_cast<char*>(role_.c_str());
  stats.timestamp_ns = WallClockNs();
  stats.values._buffer = wire_values.data();
  stats.values._length = stats.values._maximum = static_cast<uint32_t>(wire_values.size());
  stats.values._release = false;
  try {
    writer_.Write(stats);
  } catch (const DdsError& e) {
    spdlog::warn("{}: stats not published: {}", process_, e.what());
  }
}

}  // namespace socnav::common::dds
