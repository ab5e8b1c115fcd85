#include "common/dds/stats_publisher.h"

#include <spdlog/spdlog.h>

#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "common/dds/dds_error.h"
#include "common/dds/qos.h"
#include "common/dds/sequence.h"
#include "common/names.h"

namespace socnav::common::dds {

int64_t WallClockNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

uint64_t ParseRestarts(const char* text) {
  if (text == nullptr) return 0;
  uint64_t value = 0;
  const char* end = text + std::strlen(text);
  const auto [at, error] = std::from_chars(text, end, value);
  if (error != std::errc() || at != end || at == text) {
    throw std::invalid_argument(std::string(kRestartsVariable) + "='" + text +
                                "' is not a whole number of restarts");
  }
  return value;
}

StatsPublisher::StatsPublisher(const Participant& participant, std::string process,
                               std::string role)
    : topic_(participant),
      writer_(participant, topic_, qos::Stats()),
      process_(std::move(process)),
      role_(std::move(role)) {
  try {
    restarts_ = ParseRestarts(std::getenv(kRestartsVariable));
  } catch (const std::invalid_argument& e) {
    spdlog::warn("{}: {}; reporting 0 restarts", process_, e.what());
  }
}

void StatsPublisher::Publish(const std::vector<StatEntry>& values) const {
  // The wire struct only borrows the strings and values; nothing here is freed by DDS.
  std::vector<wire::StatValue> wire_values(values.size() + 1);
  for (std::size_t i = 0; i < values.size(); ++i) {
    wire_values[i].name = const_cast<char*>(values[i].first.c_str());
    wire_values[i].value = values[i].second;
  }
  wire_values.back().name = const_cast<char*>(stat_names::kRestarts);
  wire_values.back().value = static_cast<double>(restarts_);
  wire::Stats stats{};
  stats.process = const_cast<char*>(process_.c_str());
  stats.role = const_cast<char*>(role_.c_str());
  stats.timestamp_ns = WallClockNs();
  BorrowSequence(&stats.values, wire_values);
  try {
    writer_.Write(stats);
  } catch (const DdsError& e) {
    spdlog::warn("{}: stats not published: {}", process_, e.what());
  }
}

}  // namespace socnav::common::dds
