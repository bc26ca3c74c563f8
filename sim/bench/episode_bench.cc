// Simulator speed: wall time per episode with the fast path, and simulated seconds per wall
// second with full integration, side by side.
//
// Run: build/bin/fsrl_bench_sim   (medians of 5 repetitions)
#include <benchmark/benchmark.h>

#include <cmath>

#include "fsrl/sim/world.h"

namespace {

using namespace fsrl::sim;

// The paper's start, walking straight at full speed until the touch, then the roll-out:
// about 7.5 s simulated until the touch and 7 s of roll.
void kick_episode(benchmark::State& st, bool fast) {
  WorldParams p;
  p.fast_path = fast;
  World world(p);
  double simulated = 0;
  for (auto _ : st) {
    world.reset({{2.5, 0.02, M_PI}, 1.5, 0.0, 0.0, 0.0});
    StepResult r;
    for (int i = 0; i < 60 && !r.events.touched; ++i) r = world.step({0.12, 0, 0});
    const Outcome o = world.outcome();
    benchmark::DoNotOptimize(o.distance);
    simulated += r.observation.time;
  }
  st.counters["simulated_s_per_wall_s"] =
      benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

// 200 s that never touch the ball: the robot walks small circles far from it.
void no_touch_episode(benchmark::State& st, bool fast) {
  WorldParams p;
  p.fast_path = fast;
  World world(p);
  double simulated = 0;
  for (auto _ : st) {
    world.reset({{6.0, 2.0, 0.0}, 1.5, 0.0, 0.0, 0.0});
    StepResult r;
    while (!r.events.timeout) r = world.step({0.05, 0, 0.5});
    benchmark::DoNotOptimize(r.observation.robot.x);
    simulated += r.observation.time;
  }
  st.counters["simulated_s_per_wall_s"] =
      benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_CAPTURE(kick_episode, fast_path, true)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(kick_episode, full_integration, false)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(no_touch_episode, fast_path, true)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(no_touch_episode, full_integration, false)->Unit(benchmark::kMillisecond)
    ->Repetitions(3)->ReportAggregatesOnly(true)->Iterations(1);
BENCHMARK_MAIN();
