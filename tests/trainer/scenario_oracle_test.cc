// A scenario's own controller (function oracle(obs, event)): its commands converted to SI,
// clamped to the agents' ranges and checked on every call; evaluate --oracle runs it in place
// of the environment's; the shipped dribbler scores from the authors' start.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

#include "fsrl/run/evaluate.h"
#include "scenario_fixture.h"
#include "scripts.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
using testing_scenario::kValid;
using testing_scenario::ScenarioTest;

// kValid (agents vx 0..120 mm/s, vy -50..50 mm/s, vtheta -30..30 deg/s) with an oracle that
// returns `returned`.
std::string with_oracle(const std::string& returned) {
  return std::string(kValid) + "function oracle(obs, event) return " + returned + " end\n";
}

TEST_F(ScenarioTest, OracleCommandsAreSiAndClampedToTheAgentsRanges) {
  auto s = Scenario::load(write(with_oracle("{ vtheta = 10, vx = 60, vy = -500 }")));
  ASSERT_NE(s->oracle(), nullptr);
  EXPECT_EQ(Scenario::load(write(kValid))->oracle(), nullptr);
  KickEnvironment env(0);
  s->bind(env);
  Rng rng(1);
  s->reset(rng, env);
  s->observe(env);
  std::vector<double> command(3);
  s->oracle_command(command);
  EXPECT_DOUBLE_EQ(command[0], 0.060);                  // mm/s to m/s
  EXPECT_DOUBLE_EQ(command[1], -0.050);                 // clamped to -50 mm/s
  EXPECT_NEAR(command[2], 10 * 3.14159265358979 / 180, 1e-12);  // deg/s to rad/s
  // Its chooser decides with it at the start and after every step that does not end.
  const auto chooser = s->oracle()->candidate(0, {});
  ASSERT_NE(chooser, nullptr);
  EXPECT_EQ(s->oracle()->candidate(1, {}), nullptr);
  std::vector<double> again(3, 7.0);
  chooser->begin({}, again);
  EXPECT_EQ(again, command);
}

TEST_F(ScenarioTest, WhatOracleReturnsIsChecked) {
  const auto error = [&](const std::string& returned) {
    auto s = Scenario::load(write(with_oracle(returned)));
    KickEnvironment env(0);
    s->bind(env);
    Rng rng(1);
    s->reset(rng, env);
    s->observe(env);
    std::vector<double> command(3);
    try {
      s->oracle_command(command);
    } catch (const ScriptError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("{ vx = 1, vy = 2, vtheta = 3 }"), "");
  EXPECT_THAT(error("5"), HasSubstr(": oracle returned a number, expected one number per agent (vx, vy, vtheta)"));
  EXPECT_THAT(error("{ vx = 1, vy = 2 }"), HasSubstr("a table of 2 entries, expected one number per agent"));
  EXPECT_THAT(error("{ vx = 1, vy = 2, vtheta = 3, w = 4 }"), HasSubstr("a table of more than 3 entries"));
  EXPECT_THAT(error("{ vx = 1, vy = 2, w = 3 }"), HasSubstr("no number for agent 'vtheta', expected a number in deg/s"));
  EXPECT_THAT(error("{ vx = 0/0, vy = 2, vtheta = 3 }"), HasSubstr("NaN for agent 'vx', expected a finite number"));
  EXPECT_THAT(error("{ vx = 1, vy = -1/0, vtheta = 3 }"), HasSubstr("-inf for agent 'vy'"));
  EXPECT_THAT(error("{ vx = '1', vy = 2, vtheta = 3 }"), HasSubstr("a string for agent 'vx'"));
  EXPECT_THAT(error("{ vx = 1, vy = 2, vtheta = 3 }, 4"), HasSubstr("oracle returned 2 values, expected 1"));
  // It runs under the sandbox's limits as every function of the script.
  EXPECT_THAT(error("(function() while true do end end)()"), HasSubstr("instruction budget"));
  EXPECT_THAT(load_error(std::string(kValid) + "oracle = 3\n"),
              HasSubstr("'oracle' is a number, expected a function oracle(obs, event) or nothing"));
}

// evaluate --oracle takes the scenario's controller where it has one; where neither the
// scenario nor its environment has one, the error says both.
TEST_F(ScenarioTest, EvaluateRunsTheScenariosOracle) {
  EvaluationOptions e;
  e.scenario = write(with_oracle("{ vx = 120, vy = 0, vtheta = 0 }"));
  e.oracle = true;
  e.episodes = 1;
  const EvaluationResult walk = evaluate(e);
  EXPECT_EQ(walk.mean_of("touched"), 1.0);  // walking straight at the ball 1 m ahead
  e.scenario = std::string(kScripts) + "/mountain_car_3d.lua";
  EXPECT_THAT([&] { evaluate(e); }, ::testing::ThrowsMessage<fsrl::Error>(HasSubstr(
                                        "'mountain_car_3d' has no oracle, and " + e.scenario +
                                        " defines none (function oracle(obs, event))")));
}

// The shipped dribbler (scripts/dribble.lua's oracle) from the authors' fixed start: it reaches
// the line and scores, with the fitness below the authors' logged 20.44.
TEST(ShippedDribblerTest, ScriptedDribblerScores) {
  EvaluationOptions e;
  e.scenario = std::string(kScripts) + "/dribble.lua";
  e.oracle = true;
  e.episodes = 1;
  const EvaluationResult r = evaluate(e);
  EXPECT_EQ(r.mean_of("goal"), 1.0);
  EXPECT_EQ(r.mean_of("failed"), 0.0);
  EXPECT_LT(r.mean_of("fitness"), 15.0);
  EXPECT_GT(r.mean_of("touches"), 5.0);
}

}  // namespace
}  // namespace fsrl::trainer
