#pragma once
// Beam layout of the 2D laser, shared by the ray caster and the observation encoders.

#include <vector>

#include "idl/config.pb.h"

namespace socnav::sim {

// One laser scan: ranges in metres from the agent's centre, beam i at BeamAngles()[i].
// A reading equal to range_max means "no return"; readings are clipped to [range_min, range_max].
using Scan = std::vector<float>;

// Beam angles in radians relative to the heading: `beams` values evenly spaced from fov_min to
// fov_max inclusive (a single beam points at their middle).
std::vector<double> BeamAngles(const config::LaserConfig& laser);

}  // namespace socnav::sim
