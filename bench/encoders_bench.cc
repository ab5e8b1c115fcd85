// Observation encoders: the obstacle-map stack the replay rebuilds per sample (DESIGN.md §9),
// and the MNDS angle-range stack for comparison.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "sim/encoders.h"
#include "tests/support/circle_laser.h"

namespace socnav::sim {
namespace {

using test_support::CastScan;
using test_support::Circle;

// Ten consecutive scans of a robot driving and turning among 6 static obstacles (radius
// 0.15-0.4 m, 1.5-6 m away) and 4 pedestrians walking across: under half of the beams return.
std::vector<ScanFrame> CrowdScans(const config::LaserConfig& laser, int frames) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<Circle> statics;
  for (int i = 0; i < 6; ++i) {
    const double a = -1.4 + 2.8 * uni(rng);
    const double d = 1.5 + 4.5 * uni(rng);
    statics.push_back({{d * std::cos(a), d * std::sin(a)}, 0.15 + 0.25 * uni(rng)});
  }
  std::vector<ScanFrame> out;
  for (int k = 0; k < frames; ++k) {
    const Pose2 pose{0.06 * k, 0.01 * k, 0.04 * k};
    std::vector<Circle> world = statics;
    for (int p = 0; p < 4; ++p) {
      world.push_back({{1.5 + 0.7 * p, -2.0 + p + 0.1 * k * (p % 2 == 0 ? 1 : -1)}, 0.25});
    }
    out.push_back({CastScan(laser, pose, world), pose});
  }
  return out;
}

double ReturnFraction(const std::vector<ScanFrame>& frames, const config::LaserConfig& laser) {
  std::size_t returns = 0;
  std::size_t beams = 0;
  for (const ScanFrame& f : frames) {
    for (const float r : f.ranges) returns += r < static_cast<float>(laser.range_max_m());
    beams += f.ranges.size();
  }
  return static_cast<double>(returns) / beams;
}

void BM_ObstacleMapStack(benchmark::State& state) {
  const config::LaserConfig laser;
  const config::MapConfig map;
  const ObstacleMapEncoder encoder(map, laser);
  const std::vector<ScanFrame> frames = CrowdScans(laser, map.frames());
  ScanWindow window;
  for (const ScanFrame& f : frames) window.push_back(&f);
  std::vector<uint8_t> stack(static_cast<std::size_t>(map.frames()) * map.rows() * map.cols());
  for (auto _ : state) {
    encoder.EncodeBinary(window, stack.data());
    benchmark::DoNotOptimize(stack.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["return_fraction"] = ReturnFraction(frames, laser);
}
BENCHMARK(BM_ObstacleMapStack);

void BM_AngleRangeStack(benchmark::State& state) {
  const config::LaserConfig laser;
  const config::MapConfig map;
  const AngleRangeEncoder encoder(map.frames(), 360, laser);
  const std::vector<ScanFrame> frames = CrowdScans(laser, map.frames());
  ScanWindow window;
  for (const ScanFrame& f : frames) window.push_back(&f);
  std::vector<float> stack(static_cast<std::size_t>(map.frames()) * 360);
  for (auto _ : state) {
    encoder.Encode(window, stack.data());
    benchmark::DoNotOptimize(stack.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["return_fraction"] = ReturnFraction(frames, laser);
}
BENCHMARK(BM_AngleRangeStack);

}  // namespace
}  // namespace socnav::sim
