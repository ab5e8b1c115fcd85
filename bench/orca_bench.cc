// BM_OrcaStep/N: one ORCA step (sim/orca.h: every agent's new velocity, then the move) of N
// pedestrians in CrowdNav's circle crossing (radius 4 m, goals at the antipode, CrowdNav's ORCA
// parameters, 0.25 s steps), a new seeded episode every 25 s; us_per_agent_step is the time of
// one agent's share. BM_OrcaStep_Obstacles/N adds BM_SimStep's kind of world: arena walls and
// ten boxes and discs.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "sim/orca.h"
#include "tests/support/circle_crossing.h"

namespace socnav::sim {
namespace {

constexpr double kStep = 0.25;
constexpr int kEpisodeSteps = 100;

struct Episode {
  std::vector<OrcaAgent> agents;
  std::vector<Eigen::Vector2d> goals;
};

Episode NewEpisode(int humans, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Episode e;
  for (const test_support::Crossing& c : test_support::CircleCrossing(humans, 0.3, 4.0, rng)) {
    OrcaAgent a;
    a.position = c.start;
    e.agents.push_back(a);
    e.goals.push_back(c.goal);
  }
  return e;
}

// Boxes and discs off the circle (between 1.2 and 2.5 m from the centre) and walls round a
// 12 m arena.
PedestrianObstacles CrowdedWorld() {
  PedestrianObstacles o;
  o.polygons.push_back(ArenaWalls(12.0, 12.0));
  for (int k = 0; k < 10; ++k) {
    const double angle = 2.0 * M_PI * k / 10;
    const double r = k % 2 ? 1.2 : 2.5;
    const Eigen::Vector2d center(r * std::cos(angle), r * std::sin(angle));
    if (k % 2) {
      o.circles.push_back({center, 0.25});
    } else {
      o.polygons.push_back(BoxPolygon(center, angle, 0.3, 0.2));
    }
  }
  return o;
}

void RunOrcaStep(benchmark::State& state, const PedestrianObstacles& world) {
  const int humans = static_cast<int>(state.range(0));
  const OrcaObstacles obstacles(world);
  const OrcaParams params;
  uint64_t seed = 1000;
  Episode e = NewEpisode(humans, seed);
  int step = 0;
  for (auto _ : state) {
    for (int i = 0; i < humans; ++i) {
      e.agents[i].preferred_velocity =
          GoalSeekingVelocity(e.agents[i].position, e.goals[i], e.agents[i].max_speed);
    }
    OrcaStep(obstacles, params, kStep, &e.agents);
    benchmark::DoNotOptimize(e.agents.data());
    if (++step == kEpisodeSteps) {
      state.PauseTiming();
      e = NewEpisode(humans, ++seed);
      step = 0;
      state.ResumeTiming();
    }
  }
  const double agent_steps = static_cast<double>(state.iterations()) * humans;
  state.SetItemsProcessed(static_cast<int64_t>(agent_steps));
  state.counters["us_per_agent_step"] = benchmark::Counter(
      agent_steps * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_OrcaStep(benchmark::State& state) { RunOrcaStep(state, {}); }
void BM_OrcaStep_Obstacles(benchmark::State& state) { RunOrcaStep(state, CrowdedWorld()); }

BENCHMARK(BM_OrcaStep)->Arg(5)->Arg(20);
BENCHMARK(BM_OrcaStep_Obstacles)->Arg(5)->Arg(20);

}  // namespace
}  // namespace socnav::sim
