// The fast path over whole dribbles, 15 to 25 touches each, against full integration: the
// shipped scripted dribbler (scripts/dribble_common.lua's oracle) from the authors' start and
// from 8 held-out starts (dribble_random_starts.lua), once in each world. A closed loop: the
// controller sees the world it is in, so after a few pushes the two dribbles are the same
// behaviour, not the same trajectory (a push a few millimetres longer moves the next touch by a
// step), and what must agree is what the scenario reports.
//
// The fast world is the soccer field's (its ball integrated by its own equations). Tolerances
// (docs/simulator.md has the figures): per dribble, the same outcome (goal, failure) and the
// fitness within 3 points (worst measured 1.8); over the 8 held-out starts, the mean fitness
// within 1 point (measured 0.13), the mean speed within 1.5 points of % (0.6), the mean touches
// within 15 % (2 %).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "fsrl/environments/kick_environment.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/scenario/scenario.h"
#include "scripts.h"

namespace fsrl::trainer {
namespace {

struct Dribble {
  double fitness, speed, faults, goal, failed, time_to_line, touches;
};

Dribble dribble(const std::string& script, std::uint64_t seed, bool fast) {
  auto s = Scenario::load(std::string(kScripts) + "/" + script);
  sim::WorldParams p = soccer_field_params();
  p.fast_path = fast;
  KickEnvironment env(0, p, KickRules::kPlayOn);
  s->bind(env);
  const JoinedMetrics metrics(metrics_of(env), s->episode_metrics());
  Rng rng(seed);
  run_episode(*s, env, *s->oracle()->candidate(0, {}), rng, s->spec().state.size());
  std::vector<double> v(metrics.metric_names().size());
  metrics.metrics(v);
  auto get = [&](const char* name) {
    const auto names = metrics.metric_names();
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return v[i];
    }
    ADD_FAILURE() << "no metric " << name;
    return 0.0;
  };
  return {get("fitness"), get("speed"), get("faults"), get("goal"), get("failed"), get("time_to_line"), get("touches")};
}

// One start in both worlds: the same outcome, the fitness within 3 points.
std::pair<Dribble, Dribble> compare(const std::string& script, std::uint64_t seed) {
  SCOPED_TRACE(script + " seed " + std::to_string(seed));
  const Dribble full = dribble(script, seed, false), fast = dribble(script, seed, true);
  std::printf("%s seed %llu: full / fast: fitness %.2f / %.2f, speed %.2f / %.2f, faults %.2f / %.2f, "
              "time %.2f / %.2f s, touches %.0f / %.0f\n",
              script.c_str(), static_cast<unsigned long long>(seed), full.fitness, fast.fitness, full.speed,
              fast.speed, full.faults, fast.faults, full.time_to_line, fast.time_to_line, full.touches, fast.touches);
  EXPECT_EQ(full.goal, fast.goal);
  EXPECT_EQ(full.failed, fast.failed);
  EXPECT_NEAR(full.fitness, fast.fitness, 3.0);
  EXPECT_GE(full.touches, 10);  // many touches: what this test is about
  return {full, fast};
}

TEST(DribbleFastPathTest, AgreesWithFullIntegrationFromTheAuthorsStart) {
  const auto [full, fast] = compare("dribble.lua", 1);
  EXPECT_EQ(full.goal, 1.0);
}

TEST(DribbleFastPathTest, AgreesWithFullIntegrationOverHeldOutStarts) {
  Dribble full{}, fast{};
  const int n = 8;
  for (std::uint64_t seed = 11; seed < 11 + n; ++seed) {
    const auto [a, b] = compare("dribble_random_starts.lua", seed);
    full.fitness += a.fitness / n, fast.fitness += b.fitness / n;
    full.speed += a.speed / n, fast.speed += b.speed / n;
    full.touches += a.touches / n, fast.touches += b.touches / n;
  }
  std::printf("means over %d starts: full / fast: fitness %.2f / %.2f, speed %.2f / %.2f, touches %.2f / %.2f\n", n,
              full.fitness, fast.fitness, full.speed, fast.speed, full.touches, fast.touches);
  EXPECT_NEAR(full.fitness, fast.fitness, 1.0);
  EXPECT_NEAR(full.speed, fast.speed, 1.5);
  EXPECT_NEAR(full.touches, fast.touches, 0.15 * full.touches);
}

}  // namespace
}  // namespace fsrl::trainer
