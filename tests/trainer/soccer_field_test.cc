// A scenario on `soccer_field` (the kick world playing on), through the stepper as Python drives
// it: walking straight at the ball, the robot pushes it again and again, each touch reaches the
// script as an event, and only the script's terminal ends the episode.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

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

TEST(SoccerFieldTest, AScenarioSeesEveryTouchAndEndsTheEpisodeItself) {
  test::TempDir dir;
  std::ofstream(dir.file("push.lua")) << kPush;
  ScenarioStepper stepper(dir.file("push.lua"), 1);
  EXPECT_EQ(stepper.metric_names(), (std::vector<std::string>{"touches", "ball_travel", "sim_time", "seen"}));
  stepper.reset();
  const std::int64_t forward[] = {1, 0, 0};
  ScenarioStepper::StepResult r;
  int steps = 0;
  while (!r.terminated && !r.truncated && steps < 500) {
    r = stepper.step(forward);
    ++steps;
  }
  EXPECT_TRUE(r.terminated) << "after " << steps << " half-steps";
  std::vector<double> m(4);
  stepper.metrics(m);
  EXPECT_GE(m[0], 3);     // pushed again and again
  EXPECT_EQ(m[3], m[0]);  // the script saw each touch
  EXPECT_GT(m[1], 5.9);   // from x = 6.2 to within 0.2 m of the line
  EXPECT_LT(m[2], 90);
}

}  // namespace
}  // namespace fsrl::trainer
