// A scenario on `soccer_field` (the kick world playing on), through the stepper as Python drives
// it: walking straight at the ball, the robot pushes it again and again, each touch reaches the
// script as an event, and only the script's terminal ends the episode.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "fsrl/error.h"
#include "fsrl/run/scenario_stepper.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

constexpr const char* kPush = R"(
scenario { name = "push", environment = "soccer_field" }
state {
  continuous { name = "dx", unit = "m", min = -1, max = 7, cores = 9 },
  discrete { name = "phaseType", values = 2 },
}
agents {
  agent { name = "vx", unit = "mm/s", values = { 0, 100 } },
  agent { name = "vy", unit = "mm/s", values = { 0 } },
  agent { name = "vtheta", unit = "deg/s", values = { 0 } },
}
local touches_seen = 0
function reset(rng, world)
  touches_seen = 0
  return { robot = { x = 6.5, y = 0.05, theta = math.pi }, ball = { x = 6.2, y = 0 }, target = { x = 0, y = 0 } }
end
function features(obs) return { obs.ball.x, obs.phase_type } end
function reward(obs, event)
  -- the step's command as decided, in SI (vx 0 or 100 mm/s here)
  assert(obs.command.vx == 0 or math.abs(obs.command.vx - 0.1) < 1e-12, "command.vx " .. obs.command.vx)
  assert(obs.command.vy == 0 and obs.command.vtheta == 0)
  if event.touched then
    touches_seen = touches_seen + 1
    assert(event.foot == "left" or event.foot == "right")
    assert(obs.touches == touches_seen)
  end
  return -1
end
function terminal(obs, event) return obs.ball.x < 0.2 or obs.time > 90 end
metrics { metric { name = "seen", unit = "touches" } }
function episode_metrics(obs, event) return { seen = touches_seen } end
)";

// An episode from reset with the same actions at every step, until it ends (at most 500
// half-steps); `steps` receives how many it took.
ScenarioStepper::StepResult run_episode_of(ScenarioStepper& stepper, const std::int64_t (&actions)[3], int& steps) {
  stepper.reset();
  ScenarioStepper::StepResult r;
  for (steps = 0; !r.terminated && !r.truncated && steps < 500; ++steps) r = stepper.step(actions);
  return r;
}

// kPush on the kick world, with a time limit in its start.
std::string bad_kick() {
  std::string s = kPush;
  s.replace(s.find("soccer_field"), 12, "inwalk_kick");
  const std::string from = "target = { x = 0, y = 0 } }";
  s.replace(s.find(from), from.size(), "target = { x = 0, y = 0 }, time_limit = 10 }");
  return s;
}

TEST(SoccerFieldTest, AScenarioSeesEveryTouchAndEndsTheEpisodeItself) {
  test::TempDir dir;
  std::ofstream(dir.file("push.lua")) << kPush;
  ScenarioStepper stepper(dir.file("push.lua"), 1);
  EXPECT_EQ(stepper.metric_names(), (std::vector<std::string>{"touches", "ball_travel", "sim_time", "seen"}));
  const std::int64_t forward[] = {1, 0, 0};
  int steps = 0;
  const ScenarioStepper::StepResult r = run_episode_of(stepper, forward, steps);
  EXPECT_TRUE(r.terminated) << "after " << steps << " half-steps";
  std::vector<double> m(4);
  stepper.metrics(m);
  EXPECT_GE(m[0], 3);     // pushed again and again
  EXPECT_EQ(m[3], m[0]);  // the script saw each touch
  EXPECT_GT(m[1], 5.9);   // from x = 6.2 to within 0.2 m of the line
  EXPECT_LT(m[2], 90);
}

// A start may give the episode a time limit of its own: the environment ends it there (truncated,
// event.timeout), as at the world's 200 s; a limit beyond those is refused, and the kick world,
// which ends at the first touch, knows no such key.
TEST(SoccerFieldTest, AStartDeclaresItsEpisodesTimeLimit) {
  test::TempDir dir;
  std::string text = kPush;
  const std::string from = "target = { x = 0, y = 0 } }";
  text.replace(text.find(from), from.size(), "target = { x = 0, y = 0 }, time_limit = 10 }");
  std::ofstream(dir.file("limited.lua")) << text;
  ScenarioStepper stepper(dir.file("limited.lua"), 1);
  const std::int64_t still[] = {0, 0, 0};
  int steps = 0;
  const ScenarioStepper::StepResult r = run_episode_of(stepper, still, steps);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(steps, 39);  // the first half-step at or past 10 s: 39 x 0.2625 s = 10.24 s
  for (const auto& [limit, message] : {std::pair{"0", "start: time_limit 0 must be in (0, 200] s"},
                                       std::pair{"201", "time_limit 201 must be in (0, 200] s"}}) {
    std::string bad = kPush;
    bad.replace(bad.find(from), from.size(), std::string("target = { x = 0, y = 0 }, time_limit = ") + limit + " }");
    std::ofstream(dir.file("bad.lua")) << bad;
    ScenarioStepper s(dir.file("bad.lua"), 1);
    EXPECT_THAT([&] { s.reset(); }, testing::ThrowsMessage<Error>(testing::HasSubstr(message)));
  }
  std::string kick = bad_kick();
  std::ofstream(dir.file("kick.lua")) << kick;
  ScenarioStepper k(dir.file("kick.lua"), 1);
  EXPECT_THAT([&] { k.reset(); }, testing::ThrowsMessage<ScriptError>(testing::HasSubstr("time_limit")));
}

// The scenario sets the gait's half-step (scenario { world = { half_step = 0.2 } }): the world
// describes it to reset, and a decision per half-step lands every 0.2 s (the same 10 s time
// limit ends the 50th). A value out of range or a setting the world does not know stops the
// load, naming it; a setting that is no number is refused by the declaration.
TEST(SoccerFieldTest, AScenarioSetsTheGaitsHalfStep) {
  test::TempDir dir;
  const std::string head = "scenario { name = \"push\", environment = \"soccer_field\" }";
  const auto with_world = [&](const std::string& world, const char* file) {
    std::string text = kPush;
    text.replace(text.find(head), head.size(),
                 "scenario { name = \"push\", environment = \"soccer_field\", world = " + world + " }");
    const std::string from = "target = { x = 0, y = 0 } }";
    text.replace(text.find(from), from.size(), "target = { x = 0, y = 0 }, time_limit = 10 }");
    const std::string reset = "  touches_seen = 0\n";
    text.replace(text.find(reset), reset.size(), reset + "  assert(world.half_step == 0.2, 'half_step ' .. world.half_step)\n");
    std::ofstream(dir.file(file)) << text;
    return dir.file(file);
  };
  ScenarioStepper stepper(with_world("{ half_step = 0.2 }", "fast.lua"), 1);
  const std::int64_t still[] = {0, 0, 0};
  int steps = 0;
  const ScenarioStepper::StepResult r = run_episode_of(stepper, still, steps);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(steps, 50);  // 50 x 0.2 s = 10 s
  const std::pair<const char*, const char*> bad[] = {
      {"{ half_step = 0.01 }", "environment 'soccer_field': world.half_step must be in [0.15, 0.5], got 0.01"},
      {"{ gait = 1 }", "environment 'soccer_field' has no world setting 'gait' (it knows: half_step, max_change)"},
      {"{ half_step = 'fast' }", "scenario: world: half_step must be a finite number"},
      {"{ half_step = 0/0 }", "scenario: world: half_step must be a finite number"},
      {"{ }", "scenario: world: no entries"},
  };
  for (const auto& [world, message] : bad) {
    EXPECT_THAT([&] { ScenarioStepper(with_world(world, "bad.lua"), 1); },
                testing::ThrowsMessage<ScriptError>(testing::HasSubstr(message))) << world;
  }
}

}  // namespace
}  // namespace fsrl::trainer
