// A scenario's optional functions. Its own controller, oracle(obs, event): its commands converted
// to SI, clamped to the agents' ranges and checked on every call; evaluate --oracle runs it in
// place of the environment's; the shipped dribbler scores from the authors' start. What its
// pictures shade, highlight(obs, event): checked names, drawn as bands with the touches.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <vector>

#include "fsrl/run/evaluate.h"
#include "scenario_fixture.h"
#include "scripts.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
using testing_scenario::kValid;
using testing_scenario::ScenarioTest;

// The scenario at `path`, bound to `env` and observing the start of an episode.
std::unique_ptr<Scenario> started(const std::string& path, KickEnvironment& env) {
  auto s = Scenario::load(path);
  s->bind(env);
  Rng rng(1);
  s->reset(rng, env);
  s->observe(env);
  return s;
}

// kValid (agents vx 0..120 mm/s, vy -50..50 mm/s, vtheta -30..30 deg/s) with an oracle that
// returns `returned`.
std::string with_oracle(const std::string& returned) {
  return std::string(kValid) + "function oracle(obs, event) return " + returned + " end\n";
}

TEST_F(ScenarioTest, OracleCommandsAreSiAndClampedToTheAgentsRanges) {
  KickEnvironment env(0);
  auto s = started(write(with_oracle("{ vtheta = 10, vx = 60, vy = -500 }")), env);
  ASSERT_NE(s->oracle(), nullptr);
  EXPECT_EQ(Scenario::load(write(kValid))->oracle(), nullptr);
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

// Declared actuation limits hold in evaluate as in training (the same episode loop): an oracle
// asking 120 mm/s from rest walks 30, 60, 90 mm/s over three steps at max_change 30.
TEST_F(ScenarioTest, EvaluateWalksTheLimitedCommand) {
  std::string text = replaced("function terminal(obs, event) return event.touched end",
                              "local steps = 0\n"
                              "function terminal(obs, event) steps = steps + 1; return steps % 3 == 0 end\n"
                              "actuation { max_change = { vx = 30 } }\n"
                              "metrics { metric { name = \"walked\", unit = \"mm/s\" } }\n"
                              "function episode_metrics(obs, event) return { walked = obs.command.vx * 1000 } end\n");
  text += "function oracle(obs, event) return { vx = 120, vy = 0, vtheta = 0 } end\n";
  EvaluationOptions e;
  e.scenario = write(text);
  e.oracle = true;
  e.episodes = 2;
  EXPECT_NEAR(evaluate(e).mean_of("walked"), 90.0, 1e-9);
}

TEST_F(ScenarioTest, WhatOracleReturnsIsChecked) {
  const auto error = [&](const std::string& returned) {
    KickEnvironment env(0);
    auto s = started(write(with_oracle(returned)), env);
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

// The same rule on the table's nearest node of the state (scripts/dribble_table_oracle.lua) still
// scores from the authors' start, but the coarser state costs it: slower and more often in the
// fault state than the dribbler that reads the world (docs/results.md: 13.5 against 10.5).
TEST(ShippedDribblerTest, TheDribblerOnTheTablesNodesScoresWorse) {
  EvaluationOptions e;
  e.oracle = true;
  e.episodes = 1;
  e.scenario = std::string(kScripts) + "/dribble.lua";
  const EvaluationResult world = evaluate(e);
  e.scenario = std::string(kScripts) + "/dribble_table_oracle.lua";
  const EvaluationResult nodes = evaluate(e);
  EXPECT_EQ(nodes.mean_of("goal"), 1.0);
  EXPECT_LT(nodes.mean_of("fitness"), 20.0);
  EXPECT_GT(nodes.mean_of("fitness"), world.mean_of("fitness") + 1.0);
  EXPECT_GT(nodes.mean_of("faults"), world.mean_of("faults"));
}

TEST_F(ScenarioTest, WhatHighlightReturnsIsChecked) {
  const auto highlight = [&](const std::string& returned) {
    KickEnvironment env(0);
    auto s = started(write(std::string(kValid) + "function highlight(obs, event) return " + returned + " end\n"), env);
    EXPECT_TRUE(s->has_highlight());
    try {
      return "ok " + s->highlight();
    } catch (const ScriptError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(highlight("'fault state'"), "ok fault state");
  EXPECT_EQ(highlight("false"), "ok ");
  EXPECT_EQ(highlight("nil"), "ok ");
  EXPECT_THAT(highlight("true"), HasSubstr(": highlight returned true, expected a name (a string), false or nil"));
  EXPECT_THAT(highlight("3"), HasSubstr("returned a number, expected a name"));
  EXPECT_THAT(highlight("''"), HasSubstr("expected a name of 1 to 40 bytes of clean text"));
  EXPECT_THAT(highlight("string.rep('a', 41)"), HasSubstr("expected a name of 1 to 40 bytes"));
  EXPECT_THAT(highlight("'a\\nb'"), HasSubstr("returned 'a\\nb', expected a name"));
  EXPECT_FALSE(Scenario::load(write(kValid))->has_highlight());
  EXPECT_EQ(Scenario::load(write(kValid))->highlight(), "");
  EXPECT_THAT(load_error(std::string(kValid) + "highlight = {}\n"),
              HasSubstr("'highlight' is a table, expected a function highlight(obs, event) or nothing"));
}

// The picture of a dribble: a cross at each touch, the highlighted steps as bands named in the
// legend, the headline metrics in the title.
TEST(ShippedDribblerTest, PictureShowsEachTouchAndTheFaultState) {
  EvaluationOptions e;
  e.scenario = std::string(kScripts) + "/dribble_random_starts.lua";
  e.oracle = true;
  e.episodes = 1;
  e.seed = 5;
  fsrl::test::TempDir dir;
  e.svg = dir.file("d.svg");
  const EvaluationResult r = evaluate(e);
  std::ifstream in(e.svg);
  std::stringstream svg;
  svg << in.rdbuf();
  const std::string text = svg.str();
  auto count = [&](const std::string& what) {
    int n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("stroke='#e53935' stroke-width='3'"), static_cast<int>(r.mean_of("touches")));
  EXPECT_GT(r.mean_of("faults"), 0.0);  // this start begins off the line: some fault state to shade
  EXPECT_GE(count("stroke='#e53935' stroke-opacity='0.55'"), 1);
  EXPECT_THAT(text, HasSubstr("red band: fault state"));
  EXPECT_THAT(text, HasSubstr("oracle, episode 1 (the first with a touch): fitness "));
}

}  // namespace
}  // namespace fsrl::trainer
