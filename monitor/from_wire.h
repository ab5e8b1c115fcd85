#pragma once
// Received Stats and EpisodeResult samples as the monitor's DDS-free records.

#include "common/dds/wire_types.h"
#include "monitor/monitor_state.h"

namespace socnav::monitor {

// A copy of `in` (null strings read as empty).
ProcessStats FromWire(const wire::Stats& in);

// A copy of `in` (a null scenario reads as empty).
EpisodeRecord FromWire(const wire::EpisodeResult& in);

}  // namespace socnav::monitor
