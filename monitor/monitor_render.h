#pragma once
// The live table of socnav-monitor (DDS-free): one row per process, then the recent outcome
// rates per scenario.

#include <cstdint>
#include <string>

#include "common/names.h"
#include "monitor/monitor_state.h"

namespace socnav::monitor {

// The stat names the table shows when a process reports them.
namespace stat_names = common::stat_names;

// Stats older than this mark their process STALE: every process publishes once a second, so a
// stopped or hung one shows within two seconds.
inline constexpr double kStaleAfterS = 2.0;

// The process table and the scenario table as plain text lines; "-" where a value is not
// reported. AGE_S is how old each process's stats are at `now_ns` (wall clock), STATE "up" or,
// past kStaleAfterS, "STALE".
std::string RenderTable(const MonitorState& state, int64_t now_ns);

// The age of every process's latest stats at `now_ns`: a "# process age_s" line, then one
// "<process> <age_s>" line per process (what deploy/launch.sh reads to restart hung processes).
std::string RenderLiveness(const MonitorState& state, int64_t now_ns);

// The ANSI sequence that clears the terminal and homes the cursor (for the live view).
inline constexpr char kClearScreen[] = "\x1b[2J\x1b[H";

}  // namespace socnav::monitor
