// Simulator speed: wall time per episode with the fast path (its ball integrated by Simbody, the
// kick world's, or by its own equations, the soccer field's) and with full integration, side by
// side: a kick, 200 s without a touch, a dribble.
//
// Run: build/bin/fsrl_bench_sim   (medians of 5 repetitions)
#include <benchmark/benchmark.h>

#include <cmath>

#include "fsrl/sim/world.h"

namespace {

using namespace fsrl::sim;

enum Mode { kFull, kFastSimbody, kFastOwn };

WorldParams params(Mode mode) {
  WorldParams p;
  p.fast_path = mode != kFull;
  if (mode == kFastOwn) p.ball_integrator = WorldParams::BallIntegrator::kOwnEquations;
  return p;
}

// The paper's start, walking straight at full speed until the touch, then the roll-out:
// about 7.5 s simulated until the touch and 7 s of roll.
void kick_episode(benchmark::State& st, Mode mode) {
  World world(params(mode));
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
void no_touch_episode(benchmark::State& st, Mode mode) {
  World world(params(mode));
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

// A dribble: the ball 0.3 m in front of the robot 6.5 m from the goal line, the robot walking
// straight at 0.1 m/s (the authors' top dribbling speed) and so pushing the ball again and again
// until it is within 0.2 m of the line or 400 half-steps (105 s) have passed. Counters: the
// touches and the simulated seconds per episode.
void dribble_episode(benchmark::State& st, Mode mode) {
  World world(params(mode));
  double simulated = 0, touches = 0, episodes = 0;
  for (auto _ : st) {
    StepResult r;
    r.observation = world.reset({{6.5, 0.05, M_PI}, 6.2, 0.0, 0.0, 0.0});
    for (int i = 0; i < 400 && r.observation.ball.x > 0.2; ++i) {
      r = world.step({0.10, 0, 0});
      touches += r.events.contact ? 1 : 0;
    }
    benchmark::DoNotOptimize(r.observation.ball.x);
    simulated += r.observation.time;
    episodes += 1;
  }
  st.counters["touches"] = touches / episodes;
  st.counters["simulated_s"] = simulated / episodes;
}

}  // namespace

BENCHMARK_CAPTURE(dribble_episode, fast_path, kFastSimbody)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(dribble_episode, fast_path_own_equations, kFastOwn)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(dribble_episode, full_integration, kFull)->Unit(benchmark::kMillisecond)
    ->Repetitions(3)->ReportAggregatesOnly(true)->Iterations(1);
BENCHMARK_CAPTURE(kick_episode, fast_path, kFastSimbody)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(kick_episode, fast_path_own_equations, kFastOwn)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(kick_episode, full_integration, kFull)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(no_touch_episode, fast_path, kFastSimbody)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(no_touch_episode, fast_path_own_equations, kFastOwn)->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_CAPTURE(no_touch_episode, full_integration, kFull)->Unit(benchmark::kMillisecond)
    ->Repetitions(3)->ReportAggregatesOnly(true)->Iterations(1);
BENCHMARK_MAIN();
