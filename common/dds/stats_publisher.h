#pragma once
// A process's Stats samples on the Stats topic: named values stamped with the wall clock.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/dds/participant.h"
#include "common/dds/topic.h"
#include "common/dds/wire_types.h"
#include "common/dds/writer.h"

namespace socnav::common::dds {

// One named value of a Stats sample.
using StatEntry = std::pair<std::string, double>;

// Nanoseconds since the Unix epoch (the stamp of Stats and episode records).
int64_t WallClockNs();

// Writes the Stats of one process (its name and role, e.g. "actor-0" and "actor").
class StatsPublisher {
 public:
  // Creates the Stats topic and writer on `participant` with the Stats QoS.
  StatsPublisher(const Participant& participant, std::string process, std::string role);

  // Publishes `values` stamped now; a DDS failure is logged as a warning, never thrown (stats
  // must not stop the work they report on).
  void Publish(const std::vector<StatEntry>& values) const;

 private:
  Topic<wire::Stats> topic_;
  Writer<wire::Stats> writer_;
  std::string process_;
  std::string role_;
};

}  // namespace socnav::common::dds
