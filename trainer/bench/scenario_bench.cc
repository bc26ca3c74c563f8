// The Lua cost of one decision: refreshing the observation and event tables, then features,
// reward and terminal of the paper's scenarios, as a training step pays it (Google Benchmark,
// medians of repetitions). Target: at most 5 us per decision. And a whole dribble as training
// pays it but for the learning (issue 36's target: at most 50 ms per episode on one core).
//
// Run: build/bin/fsrl_bench_scenario --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "fsrl/environments/kick_environment.h"
#include "fsrl/learning/episode.h"
#include "fsrl/scenario/scenario.h"

namespace {

using namespace fsrl::trainer;

void lua_decision(benchmark::State& st, const char* script) {
  auto scenario = Scenario::load(std::string(FSRL_SCRIPTS_DIR) + "/" + script);
  KickEnvironment env(scenario->spec().decision_period);
  scenario->bind(env);
  env.start_reset({{2.5, 0.1, M_PI}, 1.5, 0, 0, 0});
  const std::vector<double> walk = {0.08, 0.0, 0.1};
  for (int i = 0; i < 6; ++i) env.step(walk);  // mid-approach, a real observation
  std::vector<double> state(scenario->spec().state.size());
  double sink = 0, reward[1];
  for (auto _ : st) {
    scenario->observe(env);
    scenario->state(state);
    sink += scenario->reward(reward);
    sink += scenario->terminal() ? 1 : 0;
  }
  benchmark::DoNotOptimize(sink);
  benchmark::DoNotOptimize(state.data());
  st.counters["lua_KiB"] = static_cast<double>(scenario->sandbox().memory_used()) / 1024;
}

// One dribble from the authors' start to the line by the scripted dribbler (scripts/dribble.lua's
// oracle), world (fast path) and Lua scenario together. Counters: decisions and touches per
// episode, simulated seconds per wall second.
void dribble_episode(benchmark::State& st) {
  auto scenario = Scenario::load(std::string(FSRL_SCRIPTS_DIR) + "/dribble.lua");
  KickEnvironment env(0, soccer_field_params(), KickRules::kPlayOn);
  scenario->bind(env);
  const auto chooser = scenario->oracle()->candidate(0, {});
  double decisions = 0, touches = 0, simulated = 0, episodes = 0;
  for (auto _ : st) {
    Rng rng(1);
    decisions += static_cast<double>(run_episode(*scenario, env, *chooser, rng, 3).decisions);
    touches += env.touches();
    simulated += env.observation().time;
    ++episodes;
  }
  st.counters["decisions"] = decisions / episodes;
  st.counters["touches"] = touches / episodes;
  st.counters["simulated_s_per_wall_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(dribble_episode)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(lua_decision, proposed_model, "inwalk_kick.lua")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(lua_decision, base_model, "inwalk_kick_base.lua")->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
