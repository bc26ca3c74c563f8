// A scenario's declared noise (noise { walk, walk_sd, perception }; scenario.h) and actuation
// limits (actuation { max_change }): the walk's factor and the perception's, checked by hand
// against the generator the scenario seeds from the start's at each reset, the limited command
// step by step, on the real soccer field; and every declaration they refuse.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "fsrl/learning/rng.h"
#include "fsrl/run/scenario_stepper.h"
#include "scenario_fixture.h"

namespace fsrl::trainer {
namespace {

using testing_scenario::ScenarioTest;
using ::testing::HasSubstr;

// The robot walks at 100 mm/s; the state shows the command the world got (obs.command, SI) and
// the ball's distance ahead; `noise` is declared after the agents.
// `vx` and `vy` are the agents' action values.
std::string walker(const std::string& noise, const std::string& vx = "{ 100 }", const std::string& vy = "{ 40 }") {
  return R"(scenario { name = "walker", environment = "soccer_field" }
state {
  continuous { name = "vx", unit = "mm/s", min = 0, max = 200, cores = 3 },
  continuous { name = "vy", unit = "mm/s", min = -200, max = 200, cores = 3 },
  continuous { name = "ahead", unit = "m", min = 0, max = 2, cores = 3 },
  discrete { name = "phaseType", values = 2 },
}
agents {
  agent { name = "vx", unit = "mm/s", values = )" + vx + R"( },
  agent { name = "vy", unit = "mm/s", values = )" + vy + R"( },
  agent { name = "vtheta", unit = "deg/s", values = { 0 } },
}
)" + noise + R"(
function reset(rng, world)
  return { robot = { x = 6.5, y = 0, theta = math.pi }, ball = { x = 5.5, y = 0.5 }, target = { x = 0, y = 0 } }
end
function features(obs)
  return { obs.command.vx * 1000, obs.command.vy * 1000, obs.robot.x - obs.ball.x, obs.phase_type }
end
function reward(obs, event) return -1 end
function terminal(obs, event) return false end
)";
}

class ScenarioNoiseTest : public ScenarioTest {
 protected:
  // The noise generator of the stepper's first episode (seed 1): the scenario's reset draws
  // nothing from the start generator, so the noise seed is its first draw.
  static Rng first_noise() { return Rng(Rng(derive_seed(1, 0)).bits()); }
};

// Walk noise: one z ~ N(0, 1) per step for every agent, each command times 1 + walk_sd z clamped
// to its own bound (vx 0.5: never reached at walk_sd 0.1; vy 0.01: always), vtheta without one.
TEST_F(ScenarioNoiseTest, TheWalkFactorIsOneNormalDrawPerStepClampedPerAgent) {
  ScenarioStepper stepper(write(walker("noise { walk = { vx = 0.5, vy = 0.01 }, walk_sd = 0.1 }")), 1);
  Rng noise = first_noise();
  stepper.reset();
  const std::int64_t actions[] = {0, 0, 0};
  int clamped = 0;
  for (int step = 0; step < 20; ++step) {
    stepper.step(actions);
    const double factor = 1 + 0.1 * noise.normal();
    EXPECT_DOUBLE_EQ(stepper.state()[0], 100 * std::clamp(factor, 0.5, 1.5)) << "step " << step;
    EXPECT_DOUBLE_EQ(stepper.state()[1], 40 * std::clamp(factor, 0.99, 1.01)) << "step " << step;
    EXPECT_NE(stepper.state()[0], 100);
    clamped += std::abs(stepper.state()[1] - 40) > 0.4 - 1e-9 ? 1 : 0;
  }
  EXPECT_GE(clamped, 15);  // |0.1 z| > 0.01 but for |z| < 0.1
  // The same seed walks the same; without noise the command is as chosen.
  ScenarioStepper again(write(walker("noise { walk = { vx = 0.5, vy = 0.01 }, walk_sd = 0.1 }"), "again.lua"), 1);
  again.reset();
  for (int step = 0; step < 20; ++step) again.step(actions);
  stepper.reset(1);
  for (int step = 0; step < 20; ++step) stepper.step(actions);
  EXPECT_EQ(std::vector<double>(again.state().begin(), again.state().end()),
            std::vector<double>(stepper.state().begin(), stepper.state().end()));
  ScenarioStepper plain(write(walker(""), "plain.lua"), 1);
  plain.reset();
  plain.step(actions);
  EXPECT_EQ(plain.state()[0], 100);
  EXPECT_EQ(plain.state()[1], 40);
}

// Perception noise: every continuous feature times one 1 + u, u ~ U(-p, p), per state; the
// discrete one untouched. Against the same world without it.
TEST_F(ScenarioNoiseTest, PerceptionScalesEveryContinuousFeatureByOneDraw) {
  ScenarioStepper noisy(write(walker("noise { perception = 0.2 }")), 1);
  ScenarioStepper plain(write(walker(""), "plain.lua"), 1);
  Rng noise = first_noise();
  const std::int64_t actions[] = {0, 0, 0};
  for (int step = 0; step <= 10; ++step) {
    if (step == 0) {
      noisy.reset();
      plain.reset();
    } else {
      noisy.step(actions);
      plain.step(actions);
    }
    const double factor = 1 + noise.uniform(-0.2, 0.2);
    for (int i = 0; i < 3; ++i) {
      EXPECT_DOUBLE_EQ(noisy.state()[i], plain.state()[i] * factor) << "step " << step << ", feature " << i;
    }
    EXPECT_EQ(noisy.state()[3], plain.state()[3]);
    EXPECT_NE(noisy.state()[2], plain.state()[2]);
  }
}

TEST_F(ScenarioNoiseTest, RefusesWhatItCannotMean) {
  const std::pair<const char*, const char*> cases[] = {
      {"noise { perception = 0.5 }", "noise: perception must be in [0, 0.5)"},
      {"noise { perception = -0.1 }", "noise: perception must be in [0, 0.5)"},
      {"noise { perception = 0/0 }", "'perception' must be finite"},
      {"noise { walk = { vx = 1 }, walk_sd = 0.3 }", "noise: walk.vx must be in (0, 1)"},
      {"noise { walk = { vx = 0 }, walk_sd = 0.3 }", "noise: walk.vx must be in (0, 1)"},
      {"noise { walk = { vx = 0.1 } }", "missing key 'walk_sd'"},
      {"noise { walk = { vx = 0.1 }, walk_sd = 0 }", "noise: walk_sd must be in (0, 10]"},
      {"noise { walk_sd = 0.3 }", "noise: walk_sd without walk"},
      {"noise { walk = {}, walk_sd = 0.3 }", "noise: walk: no entries"},
      {"noise { walk = { 0.1 }, walk_sd = 0.3 }", "noise: walk: keys must be names"},
      {"noise { walk = { vx = 'fast' }, walk_sd = 0.3 }", "noise: walk: vx must be a finite number"},
      {"noise { walk = { vx = 1/0 }, walk_sd = 0.3 }", "noise: walk: vx must be a finite number"},
      {"noise { walk = 0.1, walk_sd = 0.3 }", "'walk' must be a table of name = number, got number"},
      {"noise { walk = { speed = 0.1 }, walk_sd = 0.3 }", "noise: walk.speed names no agent (vx, vy, vtheta)"},
      {"noise { sensors = 0.1 }", "noise: unknown key 'sensors' (expected: walk, walk_sd, perception)"},
      {"noise { perception = 0.1 } noise { perception = 0.1 }", "noise already declared at line"},
  };
  for (const auto& [declaration, message] : cases) {
    EXPECT_THAT(load_error(walker(declaration)), HasSubstr(message)) << declaration;
  }
  // A table with more entries than there can be agents stops at the limit, before reading on.
  std::string many = "noise { walk_sd = 0.3, walk = { ";
  for (int i = 0; i < 300; ++i) many += "a" + std::to_string(i) + " = 0.1, ";
  many += "} }";
  EXPECT_THAT(load_error(walker(many)), HasSubstr("noise: walk: more than 256 entries"));
}

// The command line may set noise's numbers as any declaration's (--set noise.perception=0.1).
TEST_F(ScenarioNoiseTest, TheCommandLineSetsItsNumbers) {
  const std::string path = write(walker("noise { perception = 0.01 }"));
  EXPECT_EQ(Scenario::load(path, {}, {"noise.perception=0.1"})->spec().noise.perception, 0.1);
  EXPECT_THAT([&] { Scenario::load(path, {}, {"noise.perception=0.7"}); },
              ::testing::ThrowsMessage<ScriptError>(HasSubstr("noise: perception must be in [0, 0.5)")));
  const std::string quiet = write(walker(""), "quiet.lua");
  EXPECT_THAT([&] { Scenario::load(quiet, {}, {"noise.perception=0.1"}); },
              ::testing::ThrowsMessage<ScriptError>(HasSubstr("declares no noise { ... } to set it in")));
}

// Actuation limits: the command walked moves from the last one walked by at most max_change per
// step (the agent's unit; here vx 30 mm/s, vy 0.025 m/s declared in mm/s), from rest at each
// episode's start; vtheta has none. By hand: vx asked 100 then 0, vy 40 then -40.
TEST_F(ScenarioNoiseTest, ActuationLimitsTheChangePerStepFromRest) {
  ScenarioStepper stepper(write(walker("actuation { max_change = { vx = 30, vy = 25 } }", "{ 0, 100 }", "{ -40, 40 }")), 1);
  const double vx[] = {30, 60, 90, 100, 100, 70, 40, 10, 0, 0};
  const double vy[] = {25, 40, 40, 40, 40, 15, -10, -35, -40, -40};
  for (int episode = 0; episode < 2; ++episode) {
    stepper.reset(static_cast<std::uint64_t>(episode));
    for (int step = 0; step < 10; ++step) {
      const std::int64_t actions[] = {step < 5 ? 1 : 0, step < 5 ? 1 : 0, 0};
      stepper.step(actions);
      EXPECT_NEAR(stepper.state()[0], vx[step], 1e-9) << "episode " << episode << ", step " << step;
      EXPECT_NEAR(stepper.state()[1], vy[step], 1e-9) << "episode " << episode << ", step " << step;
    }
  }
}

// With walk noise too (Episode.m's order): the limit from the noisy speed last walked, then the
// noise on the limited command. obs.requested keeps what the agent asked for, before both (here
// in place of the state's vy: vx asked 100, then 0), and is 0 after a reset.
TEST_F(ScenarioNoiseTest, ActuationLimitsBeforeTheNoiseFromTheSpeedWalked) {
  std::string script = walker("actuation { max_change = { vx = 30 } }\n"
                              "noise { walk = { vx = 0.2 }, walk_sd = 0.1 }", "{ 0, 100 }");
  const std::string vy = "obs.command.vy * 1000";
  script.replace(script.find(vy), vy.size(), "obs.requested.vx * 1000");
  ScenarioStepper stepper(write(script), 1);
  Rng noise = first_noise();
  stepper.reset();
  EXPECT_EQ(stepper.state()[1], 0);
  double walked = 0;
  for (int step = 0; step < 12; ++step) {
    const std::int64_t actions[] = {step < 6 ? 1 : 0, 0, 0};
    stepper.step(actions);
    const double asked = step < 6 ? 100 : 0;
    walked = (walked + std::clamp(asked - walked, -30.0, 30.0)) * std::clamp(1 + 0.1 * noise.normal(), 0.8, 1.2);
    EXPECT_NEAR(stepper.state()[0], walked, 1e-9) << "step " << step;
    EXPECT_NEAR(stepper.state()[1], asked, 1e-9) << "step " << step;
  }
  stepper.reset(2);
  EXPECT_EQ(stepper.state()[1], 0);
}

TEST_F(ScenarioNoiseTest, ActuationRefusesWhatItCannotMean) {
  const std::pair<const char*, const char*> cases[] = {
      {"actuation { max_change = { vx = 0 } }", "actuation: max_change.vx must be in (0, 1e9]"},
      {"actuation { max_change = { vx = -5 } }", "actuation: max_change.vx must be in (0, 1e9]"},
      {"actuation { max_change = { vx = 1e300 } }", "actuation: max_change.vx must be in (0, 1e9]"},
      {"actuation { max_change = { vx = 0/0 } }", "actuation: max_change: vx must be a finite number"},
      {"actuation { max_change = { } }", "actuation: max_change: no entries"},
      {"actuation { max_change = { speed = 10 } }", "actuation: max_change.speed names no agent (vx, vy, vtheta)"},
      {"actuation { max_change = 10 }", "'max_change' must be a table of name = number, got number"},
      {"actuation { }", "missing key 'max_change'"},
      {"actuation { max_change = { vx = 1 }, rate = 2 }", "actuation: unknown key 'rate' (expected: max_change)"},
      {"actuation { max_change = { vx = 1 } } actuation { max_change = { vx = 1 } }", "actuation already declared at line"},
  };
  for (const auto& [declaration, message] : cases) {
    EXPECT_THAT(load_error(walker(declaration)), HasSubstr(message)) << declaration;
  }
}

}  // namespace
}  // namespace fsrl::trainer
