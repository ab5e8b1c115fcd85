#include "actors/ros2_scan.h"

#include <algorithm>
#include <cmath>

#include "sim/geometry.h"

namespace socnav::actors {
namespace {

constexpr double kTurn = 2.0 * M_PI;

bool Usable(const ScanGeometry& g, std::size_t count) {
  return count > 0 && std::isfinite(g.angle_min) && std::isfinite(g.angle_increment) &&
         g.angle_increment != 0.0 && std::isfinite(g.range_min) && std::isfinite(g.range_max) &&
         g.range_min >= 0.0 && g.range_max > g.range_min;
}

// The real beam pointing nearest `angle`, within half an increment (angles taken modulo a full
// turn); -1 when there is none.
long NearestBeam(const ScanGeometry& g, std::size_t count, double angle) {
  const double beams_per_turn = kTurn / std::abs(g.angle_increment);
  double k = sim::WrapAngle(angle - g.angle_min) / g.angle_increment;  // beams from the first
  if (k < -0.5) k += beams_per_turn;
  if (k >= beams_per_turn - 0.5) k -= beams_per_turn;
  const double i = std::floor(k + 0.5);
  return i >= 0.0 && i < static_cast<double>(count) ? static_cast<long>(i) : -1;
}

}  // namespace

ScanResampler::ScanResampler(const config::LaserConfig& laser)
    : laser_(laser), angles_(sim::BeamAngles(laser)) {}

std::optional<sim::Scan> ScanResampler::Resample(const ScanGeometry& geometry, const float* ranges,
                                                 std::size_t count) const {
  if (!Usable(geometry, count)) return std::nullopt;
  const auto none = static_cast<float>(laser_.range_max_m());
  sim::Scan scan(angles_.size(), none);
  for (std::size_t b = 0; b < angles_.size(); ++b) {
    const long i = NearestBeam(geometry, count, angles_[b]);
    if (i < 0) continue;
    const double r = ranges[i];
    if (std::isinf(r) && r < 0.0) {  // REP 117: an object too close to measure
      scan[b] = static_cast<float>(laser_.range_min_m());
      continue;
    }
    if (!std::isfinite(r) || r < geometry.range_min || r > geometry.range_max) continue;
    scan[b] = static_cast<float>(std::clamp(r, laser_.range_min_m(), laser_.range_max_m()));
  }
  return scan;
}

}  // namespace socnav::actors
