// The Lua cost of one decision: refreshing the observation and event tables, then features,
// reward and terminal of the paper's scenarios, as a training step pays it (Google Benchmark,
// medians of repetitions). Target: at most 5 us per decision.
//
// Run: build/bin/fsrl_bench_scenario --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "fsrl/environments/kick_environment.h"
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

}  // namespace

BENCHMARK_CAPTURE(lua_decision, proposed_model, "inwalk_kick.lua")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(lua_decision, base_model, "inwalk_kick_base.lua")->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
