// Scenarios: the paper's two scripts load as declared; every value a script returns is checked
// with the key, file and line in the message; an edited script is picked up at once. (The
// declarations' checks: scenario_declarations_test.cc.)
#include "fsrl/scenario/scenario.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <tuple>

#include "fsrl/learning/choosers.h"
#include "fsrl/learning/episode.h"
#include "fsrl/environments/kick_environment.h"
#include "fsrl/environments/mountain_car_3d.h"
#include "mountain_car_task.h"
#include "scenario_fixture.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

using testing_scenario::kValid;
using testing_scenario::ScenarioTest;

TEST_F(ScenarioTest, ProposedModelIsThePapers) {
  auto s = Scenario::load(kScripts + "/inwalk_kick.lua");
  const ScenarioSpec& spec = s->spec();
  EXPECT_EQ(spec.environment, "inwalk_kick");
  EXPECT_EQ(spec.decision_period, 0);  // once per half-step
  ASSERT_EQ(spec.state.size(), 4u);
  EXPECT_EQ(spec.state[0].name, "rho");
  EXPECT_EQ(spec.state[0].count, 15);
  EXPECT_EQ(spec.state[1].count, 11);
  EXPECT_EQ(spec.state[2].count, 13);
  EXPECT_EQ(spec.state[3].kind, StateDim::Kind::kDiscrete);
  ASSERT_EQ(spec.actions.size(), 3u);
  EXPECT_EQ(spec.actions[0].values.size(), 16u);
  EXPECT_EQ(spec.actions[1].values.size(), 15u);
  EXPECT_EQ(spec.actions[2].values.size(), 17u);
  EXPECT_DOUBLE_EQ(spec.actions[1].values.front(), -70);
  EXPECT_FALSE(spec.centralized);
  EXPECT_EQ(spec.learning.alpha, 0.1);
  EXPECT_EQ(spec.learning.gamma, 0.99);
  EXPECT_EQ(spec.learning.lambda, 0.9);
  EXPECT_EQ(spec.learning.decay, 15);
  EXPECT_EQ(spec.learning.episodes, 1500);
  EXPECT_EQ(spec.basis.sigma, 0.5);
  EXPECT_EQ(spec.basis.width, 3);
  EXPECT_THAT(spec.hash, MatchesRegex("[0-9a-f]{16}"));
}

TEST_F(ScenarioTest, BaseModelDecidesEveryFifthOfASecondWithoutPhaseType) {
  auto s = Scenario::load(kScripts + "/inwalk_kick_base.lua");
  EXPECT_EQ(s->spec().decision_period, 0.2);
  EXPECT_EQ(s->spec().state.size(), 3u);
  for (const auto& d : s->spec().state) EXPECT_NE(d.name, "phaseType");
}

// The variants are the proposed model declared by the same module; their summary lines name the
// touch reward's parameters as the reward uses them.
TEST_F(ScenarioTest, TheVariantsAreTheProposedModelWithTheirReward) {
  auto paper = Scenario::load(kScripts + "/inwalk_kick.lua");
  EXPECT_EQ(paper->spec().summary, "K = 50, psi0 = 300 mm, alpha0 = 14 deg");
  const struct {
    const char* file;
    const char* summary;
    std::int64_t episodes;
    double decay;
    double alpha;        // the step size: Table 2's 0.1 but in the default
    const char* kernel;  // Table 2's normalised 3-sigma Gaussians but in the default
    bool normalised;
  } variants[] = {{"inwalk_kick_k500.lua", "K = 500, psi0 = 300 mm, alpha0 = 14 deg", 1500, 15, 0.1, "gaussian3sigma", true},
                  {"inwalk_kick_sharp.lua", "K = 500, psi0 = 100 mm, alpha0 = 7 deg", 6000, 15, 0.3, "triangular", false},
                  {"inwalk_kick_sharp_quick.lua", "K = 500, psi0 = 100 mm, alpha0 = 7 deg", 6000, 60, 0.1, "gaussian3sigma", true},
                  {"inwalk_kick_long.lua", "K = 50, psi0 = 300 mm, alpha0 = 14 deg", 8000, 15, 0.1, "gaussian3sigma", true}};
  EXPECT_EQ(paper->spec().basis.kernel, "gaussian3sigma");
  EXPECT_TRUE(paper->spec().basis.normalised);
  EXPECT_EQ(paper->spec().learning.alpha, 0.1);
  for (const auto& v : variants) {
    auto variant = Scenario::load(kScripts + "/" + v.file);
    EXPECT_EQ(variant->spec().state.size(), paper->spec().state.size()) << v.file;
    EXPECT_EQ(variant->spec().actions.size(), paper->spec().actions.size()) << v.file;
    EXPECT_EQ(variant->spec().decision_period, paper->spec().decision_period) << v.file;
    EXPECT_EQ(variant->spec().basis.kernel, v.kernel) << v.file;
    EXPECT_EQ(variant->spec().basis.normalised, v.normalised) << v.file;
    EXPECT_EQ(variant->spec().basis.width, paper->spec().basis.width) << v.file;
    EXPECT_EQ(variant->spec().learning.alpha, v.alpha) << v.file;
    EXPECT_EQ(variant->spec().learning.episodes, v.episodes) << v.file;
    EXPECT_EQ(variant->spec().learning.decay, v.decay) << v.file;
    EXPECT_EQ(variant->spec().summary, v.summary) << v.file;
    EXPECT_NE(variant->spec().hash, paper->spec().hash) << v.file;
  }
  EXPECT_EQ(Scenario::load(kScripts + "/inwalk_kick_base.lua")->spec().summary, paper->spec().summary);
}

TEST_F(ScenarioTest, ProposedFeaturesAtThePapersStart) {
  auto s = Scenario::load(kScripts + "/inwalk_kick.lua");
  KickEnvironment env(0);
  s->bind(env);
  env.start_reset({{2.5, 0, M_PI}, 1.5, 0, 0, 0});
  s->observe(env);
  std::vector<double> state(4);
  s->state(state);
  EXPECT_NEAR(state[0], 1000, 1e-9);  // rho [mm]
  EXPECT_NEAR(state[1], 0, 1e-9);     // gamma
  EXPECT_NEAR(state[2], 0, 1e-9);     // phi
  double reward[1];
  EXPECT_NEAR(s->reward(reward), -1000.0 / 800, 1e-12);
  EXPECT_EQ(reward[0], s->reward(reward));
  EXPECT_FALSE(s->terminal());
  // Rotated 30 degrees to the left: the ball is 30 degrees to the right.
  env.start_reset({{2.5, 0, M_PI + M_PI / 6}, 1.5, 0, 0, 0});
  s->observe(env);
  s->state(state);
  EXPECT_NEAR(state[1], -30, 1e-9);
}

TEST_F(ScenarioTest, ResetIsReproducibleAndWithinThePapersStart) {
  auto s = Scenario::load(kScripts + "/inwalk_kick.lua");
  KickEnvironment a(0), b(0);
  s->bind(a);
  Rng r1(42), r2(42);
  std::vector<double> sa(4), sb(4);
  for (int i = 0; i < 20; ++i) {
    s->reset(r1, a);
    s->reset(r2, b);
    s->observe(a);
    s->state(sa);
    s->observe(b);
    s->state(sb);
    EXPECT_EQ(sa, sb);
    EXPECT_NEAR(sa[0], 1000, 1e-6);             // 1 m from the ball
    EXPECT_NEAR(sa[1], 0, 1e-6);                // facing it
    EXPECT_LT(std::abs(sa[2]), 90);             // |phi| < phi_max
  }
}

TEST_F(ScenarioTest, EditedScriptIsPickedUpOnTheNextLoad) {
  const std::string path = write(kValid);
  auto first = Scenario::load(path);
  EXPECT_EQ(first->spec().name, "t");
  std::ofstream(path) << replaced("name = \"t\"", "name = \"edited\"");
  auto second = Scenario::load(path);
  EXPECT_EQ(second->spec().name, "edited");
  EXPECT_NE(first->spec().hash, second->spec().hash);
}

TEST_F(ScenarioTest, BindChecksOutputsAndUnits) {
  auto s = Scenario::load(write(replaced("unit = \"deg/s\"", "unit = \"rpm\"")));
  KickEnvironment env(0);
  try {
    s->bind(env);
    FAIL() << "bind accepted rpm";
  } catch (const ScriptError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s.lua:9: agent 'vtheta': unit 'rpm' is not one of 'deg/s', 'rad/s'"));
  }
  auto t = Scenario::load(write(replaced("name = \"vtheta\"", "name = \"turn\"")));
  EXPECT_THROW(t->bind(env), ScriptError);
  MountainCar3D car;
  auto k = Scenario::load(write(kValid));
  EXPECT_THROW(k->bind(car), ScriptError);
}

TEST_F(ScenarioTest, BadReturnValuesOfEveryKind) {
  const std::string f = "function features(obs) return { 1000 * math.abs(obs.ball.x - obs.robot.x), obs.phase_type } end";
  auto features = [&](const std::string& body) { return call_error(replaced(f, "function features(obs) " + body + " end")); };
  EXPECT_THAT(features("return nil"), HasSubstr("s.lua:14: features returned a nil, expected a list of numbers"));
  EXPECT_THAT(features("return {1}"), HasSubstr("returned 1 entries, expected a list of 2 (rho, phaseType)"));
  EXPECT_THAT(features("return {1, 0, 3}"), HasSubstr("3 entries"));
  EXPECT_THAT(features("return {1, 0, x = 1}"), HasSubstr("3 entries"));
  EXPECT_THAT(features("return {'a', 0}"), HasSubstr("rho = string, expected a number"));
  EXPECT_THAT(features("return {0/0, 0}"), HasSubstr("rho = -nan, expected a finite number"));
  EXPECT_THAT(features("return {math.huge, 0}"), HasSubstr("expected a finite number"));
  EXPECT_THAT(features("return {1, 0.5}"), HasSubstr("phaseType = 0.5, expected an integer in 0..1"));
  EXPECT_THAT(features("return {1, 2}"), HasSubstr("phaseType = 2"));
  EXPECT_THAT(features("return {1, 0}, 2"), HasSubstr("features returned 2 values, expected 1"));
  EXPECT_THAT(features("error('oops')"), HasSubstr("s.lua:14: oops"));
  EXPECT_THAT(features("error('oops')"), HasSubstr("stack traceback"));
  EXPECT_THAT(features("while true do end"), HasSubstr("instruction budget"));

  const std::string r = "function reward(obs, event) return -1 end";
  auto reward = [&](const std::string& body) { return call_error(replaced(r, "function reward(obs, event) " + body + " end")); };
  EXPECT_THAT(reward("return 'x'"), HasSubstr("s.lua:15: reward returned a string, expected a number"));
  EXPECT_THAT(reward("return 0/0"), HasSubstr("expected a finite number"));
  EXPECT_THAT(reward("return 1e300"), HasSubstr("magnitude at most 1e9"));
  EXPECT_THAT(reward("return"), HasSubstr("reward returned 0 values"));
  EXPECT_THAT(reward("return obs.nothing.x"), HasSubstr("attempt to index a nil value"));

  const std::string t = "function terminal(obs, event) return event.touched end";
  auto terminal = [&](const std::string& body) { return call_error(replaced(t, "function terminal(obs, event) " + body + " end")); };
  EXPECT_THAT(terminal("return nil"), HasSubstr("s.lua:16: terminal returned a nil, expected a boolean"));
  EXPECT_THAT(terminal("return 1"), HasSubstr("terminal returned a number"));

  const std::string start = "ball = { x = 1.5, y = 0 }";
  auto reset = [&](const std::string& ball) { return call_error(replaced(start, ball)); };
  EXPECT_THAT(reset("ball = { x = 1.5 }"), HasSubstr("s.lua:11: reset returned ball.y: missing (expected a number)"));
  EXPECT_THAT(reset("ball = { x = 0/0, y = 0 }"), HasSubstr("ball.x: expected a finite number"));
  EXPECT_THAT(reset("ball = { x = 1.5, y = 0, z = 1 }"), HasSubstr("ball.z: unknown key (expected: x, y)"));
  EXPECT_THAT(reset("ball = { x = 1.5, y = 0 }, spin = 1"), HasSubstr("spin: unknown key"));
  EXPECT_THAT(reset("ball = 3"), HasSubstr("ball: expected a table, got number"));
  EXPECT_THAT(reset("ball = { x = 100, y = 0 }"), HasSubstr("reset returned a start the environment refuses"));
}

// reward may return one number per agent, keyed by the agents' names (decentralized only).
TEST_F(ScenarioTest, RewardsPerAgent) {
  const std::string per_agent = replaced("function reward(obs, event) return -1 end",
                                         "function reward(obs, event) return { vx = -1, vy = 0.5, vtheta = 2 } end");
  auto s = Scenario::load(write(per_agent));
  KickEnvironment env(0);
  s->bind(env);
  Rng rng(1);
  s->reset(rng, env);
  s->observe(env);
  double three[3], one[1];
  EXPECT_DOUBLE_EQ(s->reward(three), 0.5);  // the return's share: the agents' mean
  EXPECT_THAT(three, ElementsAre(-1, 0.5, 2));  // the environment's output order vx, vy, vtheta
  EXPECT_DOUBLE_EQ(s->reward(one), 0.5);
  EXPECT_EQ(one[0], 0.5);
  double two[2];
  EXPECT_THROW(s->reward(two), UsageError);
  // One number fills every agent's.
  auto shared = Scenario::load(write(kValid));
  shared->bind(env);
  shared->reset(rng, env);
  shared->observe(env);
  EXPECT_DOUBLE_EQ(shared->reward(three), -1);
  EXPECT_THAT(three, ElementsAre(-1, -1, -1));
  // Wrong tables, hostile ones included: named by function, agent and what came back.
  const auto error = [&](const std::string& body) {
    return call_error(replaced("function reward(obs, event) return -1 end", "function reward(obs, event) " + body + " end"));
  };
  EXPECT_THAT(error("return { vx = -1, vy = 0 }"),
              HasSubstr("returned a table of 2 entries, expected one number per agent (vx, vy, vtheta)"));
  EXPECT_THAT(error("return { vx = -1, vy = 0, vtheta = 1, extra = 1 }"),
              HasSubstr("returned a table of more than 3 entries"));
  EXPECT_THAT(error("local t = {} for i = 1, 100000 do t[i] = i end return t"),
              HasSubstr("returned a table of more than 3 entries"));
  EXPECT_THAT(error("return { vx = -1, vy = 0, vz = 1 }"), HasSubstr("returned a table without agent 'vtheta'"));
  EXPECT_THAT(error("return { -1, 0, 1 }"), HasSubstr("returned a table without agent 'vx'"));
  EXPECT_THAT(error("return { vx = -1, vy = 'x', vtheta = 1 }"),
              HasSubstr("returned for agent 'vy' a string, expected a number"));
  EXPECT_THAT(error("return { vx = -1, vy = 0/0, vtheta = 1 }"), HasSubstr("returned for agent 'vy' "));
  EXPECT_THAT(error("return { vx = -1, vy = 1e300, vtheta = 1 }"), HasSubstr("magnitude at most 1e9"));
  // A metatable cannot supply agents: the table is read rawly, its __index never runs.
  EXPECT_THAT(error("return setmetatable({ a = 1, b = 2, c = 3 }, { __index = function() return 0 end })"),
              HasSubstr("returned a table without agent 'vx'"));
  // A centralized scenario has one agent: a table is refused.
  const std::string centralized = replaced("agents {", "agents {\n  decomposition = \"centralized\",");
  const std::string shared_reward = "function reward(obs, event) return -1 end";
  std::string text = centralized;
  text.replace(text.find(shared_reward), shared_reward.size(), "function reward(obs, event) return { joint = 1 } end");
  EXPECT_THAT(call_error(text), HasSubstr("returned a table, but a centralized scenario has one agent"));
}

TEST_F(ScenarioTest, CentralizedJointActions) {
  auto s = Scenario::load(write(replaced("agents {", "agents { decomposition = \"centralized\", joint = { {0, 0, 0}, {120, 50, 30} },")));
  KickEnvironment env(0);
  s->bind(env);
  EXPECT_TRUE(s->spec().centralized);
  ASSERT_EQ(s->spec().joint_actions.size(), 2u);
  EXPECT_EQ(s->spec().joint_actions[1], (std::vector<double>{120, 50, 30}));
  EXPECT_THAT(load_error(replaced("agents {", "agents { decomposition = \"centralized\", joint = { {0, 0} },")),
              HasSubstr("joint[1] must list one value per agent (3)"));
  EXPECT_THAT(load_error(replaced("agents {", "agents { joint = { {0, 0, 0} },")), HasSubstr("joint needs decomposition"));
}

TEST_F(ScenarioTest, SharedModuleIsImportedThroughTheHost) {
  auto s = Scenario::load(kScripts + "/inwalk_kick.lua");
  // The hash covers the imported module: its text is part of the sources.
  std::ifstream m(kScripts + "/inwalk_kick_common.lua");
  std::string text((std::istreambuf_iterator<char>(m)), std::istreambuf_iterator<char>());
  EXPECT_NE(s->sandbox().sources().find(text), std::string::npos);
}

// A scenario is one Task among others: scripts/mountain_car_3d.lua and its C++ twin
// (mountain_car_task.h) declare the same problem and train to the same weights, bit for bit,
// through the one episode loop.
TEST(ScenarioTaskTest, TheLuaScenarioAndItsCxxTwinTrainAlike) {
  auto scenario = Scenario::load(kScripts + "/mountain_car_3d.lua");
  auto lua_env = make_environment("mountain_car_3d"), cxx_env = make_environment("mountain_car_3d");
  scenario->bind(*lua_env);
  LearningProblem lua_problem = scenario->spec();
  lua_problem.basis.kernel = "epanechnikov";  // finite support: a quick test
  const LearningProblem cxx_problem = tasks::mountain_car_problem("epanechnikov");
  ASSERT_EQ(lua_problem.state.size(), cxx_problem.state.size());
  for (std::size_t i = 0; i < cxx_problem.state.size(); ++i) {
    EXPECT_EQ(lua_problem.state[i].name, cxx_problem.state[i].name);
    EXPECT_EQ(lua_problem.state[i].count, cxx_problem.state[i].count);
  }
  // The authors' learning settings, declared in Lua (mountain_car_common.lua) and in C++ alike.
  const LearningParams& l = lua_problem.learning;
  const LearningParams& c = cxx_problem.learning;
  EXPECT_EQ(std::tie(l.alpha, l.gamma, l.lambda, l.exploration, l.epsilon, l.epsilon_factor, l.traces,
                     l.trace_features, l.bootstrap_at_terminal, l.bootstrap_at_cap, l.random_greedy_ties, l.episodes),
            std::tie(c.alpha, c.gamma, c.lambda, c.exploration, c.epsilon, c.epsilon_factor, c.traces,
                     c.trace_features, c.bootstrap_at_terminal, c.bootstrap_at_cap, c.random_greedy_ties, c.episodes));
  const auto plugin = fsrl::test::build_plugin("epanechnikov");
  Learner lua_learner(lua_problem, plugin), cxx_learner(cxx_problem, plugin);
  tasks::MountainCarTask cxx_task;
  Rng lua_start(1), lua_explore(2), cxx_start(1), cxx_explore(2);
  SarsaChooser lua_chooser(lua_learner, lua_explore), cxx_chooser(cxx_learner, cxx_explore);
  for (int ep = 0; ep < 3; ++ep) {
    lua_chooser.set_exploration(0.5);
    cxx_chooser.set_exploration(0.5);
    const auto a = run_episode(*scenario, *lua_env, lua_chooser, lua_start, 4);
    const auto b = run_episode(cxx_task, *cxx_env, cxx_chooser, cxx_start, 4);
    EXPECT_EQ(a.decisions, b.decisions);
    EXPECT_EQ(a.ret, b.ret);
  }
  EXPECT_EQ(lua_learner.weights(), cxx_learner.weights());
  EXPECT_NE(std::count(cxx_learner.weights().begin(), cxx_learner.weights().end(), 0.0f),
            static_cast<std::ptrdiff_t>(cxx_learner.weights().size()));  // it learned something
}

}  // namespace
}  // namespace fsrl::trainer
