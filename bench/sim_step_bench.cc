// BM_SimStep: one env step (Step + Scan of every agent) of a 4-agent world with 360 beams and
// 10 static obstacles inside walls, at the default setting (one mesh object per obstacle);
// BM_SimStep_Merged merges them into one BVH queried directly.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "sim/crowd_world.h"

namespace socnav::sim {
namespace {

constexpr int kAgents = 4;
constexpr int kObstacles = 10;

// Agents on a circle of radius 4 heading across it; boxes and cylinders drawn clear of them.
ScenarioLayout BenchLayout() {
  ScenarioLayout layout;
  for (int i = 0; i < kAgents; ++i) {
    const double a = 2.0 * M_PI * i / kAgents;
    layout.agents.push_back({{4.0 * std::cos(a), 4.0 * std::sin(a), a + M_PI},
                             {-4.0 * std::cos(a), -4.0 * std::sin(a)},
                             0.25});
  }
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> pos(-5.0, 5.0);
  std::uniform_real_distribution<double> size(0.2, 0.8);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  while (layout.obstacles.size() < kObstacles) {
    Obstacle o;
    o.shape = layout.obstacles.size() % 2 ? ObstacleShape::kCylinder : ObstacleShape::kBox;
    o.pose = {pos(rng), pos(rng), yaw(rng)};
    o.half_x = size(rng) / 2;
    o.half_y = size(rng) / 2;
    o.radius = size(rng) / 2;
    bool clear = true;
    for (const AgentSpawn& s : layout.agents) {
      clear = clear && std::hypot(s.start.x - o.pose.x, s.start.y - o.pose.y) > 1.0 &&
              std::hypot(s.goal.x - o.pose.x, s.goal.y - o.pose.y) > 1.0;
    }
    if (clear) layout.obstacles.push_back(o);
  }
  return layout;
}

void RunSimStep(benchmark::State& state, bool merged) {
  config::SimConfig sim;
  sim.set_merge_static_obstacles(merged);
  const config::LaserConfig laser;  // 360 beams over -90..90 degrees, 4 m
  CrowdWorld world(sim, laser);
  const ScenarioLayout layout = BenchLayout();
  uint64_t episode = 0;
  world.Reset(layout, episode);
  std::vector<Velocity> commands(kAgents);
  std::vector<Scan> scans(kAgents);
  int step = 0;
  for (auto _ : state) {
    for (int i = 0; i < kAgents; ++i) commands[i] = {0.8, 0.6 * std::sin(0.05 * step + i)};
    world.Step(commands);
    for (int i = 0; i < kAgents; ++i) world.Scan(i, &scans[i]);
    benchmark::DoNotOptimize(scans.data());
    ++step;
    if (world.done()) world.Reset(layout, ++episode);
  }
  const double rays = static_cast<double>(state.iterations()) * kAgents * laser.beams();
  state.SetItemsProcessed(state.iterations());
  state.counters["us_per_ray"] =
      benchmark::Counter(rays * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_SimStep(benchmark::State& state) {
  RunSimStep(state, config::SimConfig().merge_static_obstacles());
}
void BM_SimStep_Merged(benchmark::State& state) { RunSimStep(state, true); }

BENCHMARK(BM_SimStep);
BENCHMARK(BM_SimStep_Merged);

}  // namespace
}  // namespace socnav::sim
