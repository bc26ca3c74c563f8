// Every scenario shipped in scripts/ loads, binds to its environment and runs a few steps (the
// modules they import, *_common.lua, are not scenarios).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fsrl/learning/record.h"
#include "fsrl/run/scenario_stepper.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

std::vector<std::string> shipped() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(kScripts)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".lua" && name.find("_common.lua") == std::string::npos) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ShippedScenariosTest, EachLoadsBindsAndSteps) {
  const auto scenarios = shipped();
  EXPECT_GE(scenarios.size(), 12u);
  for (const std::string& path : scenarios) {
    SCOPED_TRACE(path);
    ScenarioStepper stepper(path, 1);
    stepper.reset();
    std::vector<std::int64_t> actions(stepper.action_counts().size(), 0);
    for (int i = 0; i < 5; ++i) {
      const auto r = stepper.step(actions);
      if (r.terminated || r.truncated) break;
    }
    std::vector<double> metrics(stepper.metric_names().size());
    stepper.metrics(metrics);
    for (const double m : metrics) EXPECT_TRUE(std::isfinite(m));
  }
}

// dribble_failure_penalty.lua: turning in place at full speed loses the ball beside the robot
// (a failure); that step costs every agent the penalty, -100, where dribble.lua's same step pays
// GetReward.m's own rewards, and the steps before are the same in both; the penalty changes
// rewards only: the episode's metrics (the fault state of every step, the failing one's too)
// are dribble.lua's.
TEST(ShippedScenariosTest, ADribblingFailureCostsEveryAgentThePenalty) {
  std::vector<std::vector<double>> metrics;
  const auto last_rewards = [&metrics](const std::string& script, std::vector<std::vector<double>>& all) {
    ScenarioStepper stepper(kScripts + "/" + script, 1);
    stepper.reset();
    const std::int64_t turn[] = {0, 8, 16};  // vx 0, vy 0, vtheta 40 deg/s
    ScenarioStepper::StepResult r;
    for (int i = 0; i < 200 && !r.terminated && !r.truncated; ++i) {
      r = stepper.step(turn);
      all.emplace_back(stepper.rewards().begin(), stepper.rewards().end());
    }
    EXPECT_TRUE(r.terminated) << script;
    const std::vector<std::string> names = stepper.metric_names();
    std::vector<double> m(names.size());
    stepper.metrics(m);
    const auto failed = std::find(names.begin(), names.end(), "failed");
    EXPECT_NE(failed, names.end());
    EXPECT_EQ(m[static_cast<std::size_t>(failed - names.begin())], 1.0) << script;
    metrics.push_back(m);
    return all.back();
  };
  std::vector<std::vector<double>> plain, penalised;
  const std::vector<double> theirs = last_rewards("dribble.lua", plain);
  EXPECT_EQ(last_rewards("dribble_failure_penalty.lua", penalised), (std::vector<double>{-100, -100, -100}));
  ASSERT_EQ(plain.size(), penalised.size());
  ASSERT_GT(plain.size(), 2u);
  for (const double r : theirs) EXPECT_GT(r, -10.0);
  for (std::size_t i = 0; i + 1 < plain.size(); ++i) EXPECT_EQ(plain[i], penalised[i]) << "step " << i;
  ASSERT_EQ(metrics.size(), 2u);
  EXPECT_EQ(metrics[0], metrics[1]);
}

// dribble_point.lua plays the authors' dribble in their own world (point_field): rho from the
// robot's centre, their start 247.5 mm behind the ball as dribble.lua's from the toe; walking
// straight at full speed (their acceleration limit: 33.3 mm/s per 0.2 s step) reaches the ball
// with the centre (30 mm) and pushes it about 3 m on; the module refuses a world it does not know and the
// point field's push noise elsewhere.
TEST(ShippedScenariosTest, ThePointFieldDribbleMeasuresFromTheRobotsCentreAndPushes) {
  for (const char* script : {"dribble_point.lua", "dribble.lua"}) {
    ScenarioStepper stepper(kScripts + "/" + script, 1);
    stepper.reset();
    EXPECT_NEAR(stepper.state()[0], 247.5, 247.5 * 0.00025 + 1e-9) << script;  // their perception noise
  }
  ScenarioStepper stepper(kScripts + "/dribble_point.lua", 1);
  stepper.reset();
  const std::int64_t ahead[] = {16, 8, 8};  // vx 100 mm/s, vy 0, vtheta 0
  ScenarioStepper::StepResult r;
  int steps = 0;
  for (; steps < 300 && !r.terminated && !r.truncated; ++steps) r = stepper.step(ahead);
  const std::vector<std::string> names = stepper.metric_names();
  std::vector<double> m(names.size());
  stepper.metrics(m);
  const auto metric = [&](const char* name) {
    const auto it = std::find(names.begin(), names.end(), name);
    EXPECT_NE(it, names.end()) << name;
    return it == names.end() ? std::nan("") : m[static_cast<std::size_t>(it - names.begin())];
  };
  EXPECT_GE(metric("touches"), 1);
  EXPECT_GT(metric("ball_travel"), 2.0);
  EXPECT_LT(steps, 300);
  test::TempDir dir;
  for (const char* module : {"dribble_common.lua", "inwalk_kick_common.lua"}) {
    std::filesystem::copy_file(kScripts + "/" + module, dir.file(module));
  }
  const std::pair<const char*, const char*> bad[] = {
      {"environment = 'inwalk_kick'", "environment must be \"soccer_field\" or \"point_field\""},
      {"push_noise = false", "push_noise is the point field's"},
      {"environment = 'point_field', half_step = 0.2", "half_step is the biped's (soccer_field)"},
      {"environment = 'point_field', world = { gravity = 9.81 }",
       "environment 'point_field' has no world setting 'gravity' (it knows: push_radius, friction)"},
      {"world = { half_step = 'fast' }", "scenario: world: half_step must be a finite number"},
  };
  for (const auto& [option, message] : bad) {
    std::ofstream(dir.file("bad.lua")) << "local d = import 'dribble_common'\n"
                                          "d.declare { name = 'bad', summary = 'x', basis = { kernel = 'box' },\n"
                                          "  start = d.authors_start, " << option << " }\n"
                                          "return d\n";
    EXPECT_THAT([&] { ScenarioStepper(dir.file("bad.lua"), 1); },
                testing::ThrowsMessage<ScriptError>(testing::HasSubstr(message))) << option;
  }
}

// failure_reward must be a finite number: anything else stops the load, naming it.
TEST(ShippedScenariosTest, ADribblingFailureRewardThatIsNoFiniteNumberIsRefused) {
  test::TempDir dir;
  for (const char* module : {"dribble_common.lua", "inwalk_kick_common.lua"}) {
    std::filesystem::copy_file(kScripts + "/" + module, dir.file(module));
  }
  for (const char* bad : {"0/0", "1/0", "-1/0", "'-100'", "{}"}) {
    SCOPED_TRACE(bad);
    std::ofstream(dir.file("bad.lua")) << "local d = import 'dribble_common'\n"
                                          "d.declare { name = 'bad', summary = 'x', basis = { kernel = 'box' },\n"
                                          "  start = d.authors_start, failure_reward = " << bad << " }\n"
                                          "return d\n";
    EXPECT_THAT([&] { ScenarioStepper(dir.file("bad.lua"), 1); },
                testing::ThrowsMessage<ScriptError>(testing::HasSubstr("failure_reward must be a finite number")));
  }
}

}  // namespace
}  // namespace fsrl::trainer
