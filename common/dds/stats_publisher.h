#pragma once
// A process's Stats samples on the Stats topic: named values stamped with the wall clock, and in
// each sample "restarts": how often the process's supervisor (deploy/launch.sh,
// deploy/slurm/task.sh) restarted it, from the environment variable SOCNAV_RESTARTS (0 unset).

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

// The environment variable that tells a process how often its supervisor restarted it.
inline constexpr char kRestartsVariable[] = "SOCNAV_RESTARTS";

// The restart count `text` (SOCNAV_RESTARTS' value; null: unset) says: 0 when unset; throws
// std::invalid_argument naming the variable when it is not a whole number.
uint64_t ParseRestarts(const char* text);

// Writes the Stats of one process (its name and role, e.g. "actor-0" and "actor").
class StatsPublisher {
 public:
  // Creates the Stats topic and writer on `participant` with the Stats QoS and reads
  // SOCNAV_RESTARTS (a bad value is logged and counts as 0).
  StatsPublisher(const Participant& participant, std::string process, std::string role);

  // Publishes `values` and "restarts" stamped now; a DDS failure is logged as a warning, never
  // thrown (stats must not stop the work they report on).
  void Publish(const std::vector<StatEntry>& values) const;

 private:
  Topic<wire::Stats> topic_;
  Writer<wire::Stats> writer_;
  std::string process_;
  std::string role_;
  uint64_t restarts_ = 0;
};

}  // namespace socnav::common::dds
