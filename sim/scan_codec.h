#pragma once
// Laser scans at the wire's millimetre resolution: ranges in metres <-> uint16 mm, where 0 mm
// and anything at or beyond range_max mean "no return" (decoded as range_max, as the encoders
// expect), and odometry poses at the wire's float resolution. The actor quantizes with it what
// it sends and what its encoder sees; the replay decodes with it what it stores, so both
// rebuild the same observations.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sim/geometry.h"
#include "sim/laser_geometry.h"

namespace socnav::sim {

// Quantizes a scan to whole millimetres (round to nearest, at least 1 mm); readings at or above
// range_max_m, and NaN, become 0 ("no return").
std::vector<uint16_t> ScanToMm(const Scan& scan, double range_max_m);

// Writes the metre ranges of `n` mm readings into `out` (resized to n): mm / 1000 as float, or
// range_max_m for 0 mm and readings at or beyond range_max_m.
void MmToScan(const uint16_t* mm, std::size_t n, double range_max_m, Scan* out);

// A pose as common::StepRecord carries it: x, y (m) and yaw (rad) rounded to float.
std::array<float, 3> PoseToWire(const Pose2& pose);

// A wire pose as the encoders take it (each float widened to double). Call the two out of line
// (no inline double -> float -> double round trip): GCC 12 at -O2 SLP-vectorizes such a round
// trip of adjacent fields into a plain copy, dropping the rounding.
Pose2 PoseFromWire(const std::array<float, 3>& pose);

}  // namespace socnav::sim
