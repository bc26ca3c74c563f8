// The scenario's declarations (trainer/src/scenario_declarations.cc): every declaration is
// checked as it runs, with the key, the file and the line in the message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "scenario_fixture.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
using testing_scenario::kValid;
using testing_scenario::ScenarioTest;

TEST_F(ScenarioTest, UnknownKeyNamesKeyFileAndLine) {
  const std::string m = load_error(replaced("cores = 15", "core = 15"));
  EXPECT_THAT(m, HasSubstr("s.lua:3: continuous: unknown key 'core'"));
  EXPECT_THAT(m, HasSubstr("expected: name, unit, min, max, cores"));
  EXPECT_THAT(load_error(replaced("name = \"t\",", "name = \"t\", speed = 2,")),
              HasSubstr("s.lua:1: scenario: unknown key 'speed'"));
  EXPECT_THAT(load_error(replaced("count = 3 },\n  agent { name = \"vtheta\"",
                                  "count = 3, colour = 1 },\n  agent { name = \"vtheta\"")),
              HasSubstr("s.lua:8: agent: unknown key 'colour'"));
}

TEST_F(ScenarioTest, MissingKeyNamesKeyFileAndLine) {
  EXPECT_THAT(load_error(replaced(", cores = 15", "")), HasSubstr("s.lua:3: continuous: missing key 'cores'"));
  EXPECT_THAT(load_error(replaced("values = 2", "")), HasSubstr("s.lua:4: discrete: missing key 'values'"));
  EXPECT_THAT(load_error(replaced("environment = \"inwalk_kick\"", "")),
              HasSubstr("s.lua:1: scenario: missing key 'environment'"));
}

TEST_F(ScenarioTest, BadDeclarationsAreRefused) {
  EXPECT_THAT(load_error(replaced("cores = 15", "cores = 1.5")), HasSubstr("'cores' must be an integer"));
  EXPECT_THAT(load_error(replaced("cores = 15", "cores = '15'")), HasSubstr("'cores' must be a number, got string"));
  EXPECT_THAT(load_error(replaced("min = 0, max = 800", "min = 800, max = 0")), HasSubstr("max must exceed min"));
  EXPECT_THAT(load_error(replaced("min = 0, max = 800", "min = 0, max = 0/0")), HasSubstr("'max' must be finite"));
  EXPECT_THAT(load_error(replaced("discrete { name = \"phaseType\"", "discrete { name = \"rho\"")),
              HasSubstr("state: "));
  EXPECT_THAT(load_error(replaced("agents {", "agents { decomposition = \"both\",")),
              HasSubstr("decomposition must be"));
  EXPECT_THAT(load_error(replaced("agents {", "agents { 42,")), HasSubstr("agents[1] must be agent { ... }"));
  EXPECT_THAT(load_error(replaced("state {\n", "state {\n  agent { name = \"x\", values = {1} },\n")),
              HasSubstr("state[1] must be continuous { ... } or discrete { ... }"));
  EXPECT_THAT(load_error(std::string(kValid) + "learning { alpha = 2 }\n"), HasSubstr("alpha must be in (0, 1]"));
  EXPECT_THAT(load_error(std::string(kValid) + "learning { traces = \"dutch\" }\n"), HasSubstr("traces must be"));
  EXPECT_THAT(load_error(std::string(kValid) + "basis { sigma = -1 }\n"), HasSubstr("sigma and width must be > 0"));
  EXPECT_THAT(load_error(std::string(kValid) + "scenario { name = \"again\", environment = \"x\" }\n"),
              HasSubstr("s.lua:17: scenario already declared at line 1"));
  EXPECT_THAT(load_error(replaced("environment = \"inwalk_kick\"", "environment = \"inwalk_kick\", decision = -1")),
              HasSubstr("s.lua:1: scenario: decision period must be in (0, 60] s"));
}

TEST_F(ScenarioTest, AnAgentObservesStateDimensionsByName) {
  const char* vx = "agent { name = \"vx\", unit = \"mm/s\", min = 0, max = 120, count = 4 }";
  auto with = [&](const std::string& observes) {
    return replaced(vx, "agent { name = \"vx\", unit = \"mm/s\", min = 0, max = 120, count = 4, observes = " +
                            observes + " }");
  };
  const auto scenario = Scenario::load(write(with("{ \"rho\" }")));
  EXPECT_EQ(scenario->spec().actions[0].observes, (std::vector<std::string>{"rho"}));
  EXPECT_TRUE(scenario->spec().actions[1].observes.empty());
  EXPECT_THAT(load_error(with("{ \"speed\" }")),
              HasSubstr("s.lua:7: agent 'vx' observes 'speed', which is not a state dimension (the state: rho, phaseType)"));
  EXPECT_THAT(load_error(with("{ \"phaseType\", \"rho\" }")),
              HasSubstr("s.lua:7: agent 'vx' observes 'rho' out of the state's order or twice"));
  EXPECT_THAT(load_error(with("{ \"rho\", \"rho\" }")), HasSubstr("observes 'rho' out of the state's order or twice"));
  EXPECT_THAT(load_error(with("{}")), HasSubstr("agent: 'observes' lists 0 names, expected 1 to 16"));
  EXPECT_THAT(load_error(with("\"rho\"")), HasSubstr("agent: 'observes' must be a list of names, got string"));
  EXPECT_THAT(load_error(with("{ 3 }")), HasSubstr("agent: observes[1] must be a name"));
  EXPECT_THAT(load_error(with("{ \"a b\" }")), HasSubstr("agent: observes[1] must be a name (1 to 256 of [A-Za-z0-9_.-]), got 'a b'"));
  std::string centralized = with("{ \"rho\" }");
  centralized.replace(centralized.find("agents {"), 8, "agents { decomposition = \"centralized\",");
  EXPECT_THAT(load_error(centralized),
              HasSubstr("agents: agent 'vx' observes some dimensions, but a centralized agent observes them all"));
}

TEST_F(ScenarioTest, TracesAreNamed) {
  using Traces = LearningParams::Traces;
  const auto traces = [&](const char* name) {
    return Scenario::load(write(std::string(kValid) + "learning { traces = \"" + name + "\" }\n"))->spec().learning.traces;
  };
  EXPECT_EQ(traces("replacing"), Traces::kReplacing);
  EXPECT_EQ(traces("accumulating"), Traces::kAccumulating);
  EXPECT_EQ(traces("true_online"), Traces::kTrueOnline);
  EXPECT_EQ(Scenario::load(write(kValid))->spec().learning.traces, Traces::kReplacing);
  EXPECT_THAT(load_error(std::string(kValid) + "learning { traces = \"dutch\" }\n"),
              HasSubstr("traces must be \"replacing\", \"accumulating\" or \"true_online\""));
}

// A scenario's summary line: clean text of bounded size, for titles and tables.
TEST_F(ScenarioTest, TheSummaryLineIsCleanAndBounded) {
  const auto with = [&](const std::string& summary) {
    return replaced("scenario { name = \"t\",", "scenario { summary = " + summary + ", name = \"t\",");
  };
  EXPECT_EQ(Scenario::load(write(kValid))->spec().summary, "");
  EXPECT_EQ(Scenario::load(write(with("\"K = 500, psi0 = 100 mm\"")))->spec().summary, "K = 500, psi0 = 100 mm");
  EXPECT_THAT(load_error(with("\"two\\nlines\"")),
              HasSubstr("scenario: 'summary' is not clean text: byte 3 is a control character (0x0a)"));
  EXPECT_THAT(load_error(with("\"\\xff\"")), HasSubstr("scenario: 'summary' is not clean text: byte 0 is not valid UTF-8"));
  EXPECT_EQ(Scenario::load(write(with("string.rep('x', 256)")))->spec().summary.size(), 256u);
  EXPECT_THAT(load_error(with("string.rep('x', 257)")), HasSubstr("'summary' is 257 bytes long, more than the limit of 256"));
  EXPECT_THAT(load_error(with("string.rep('x', 1 << 24)")), HasSubstr("more than the limit of 256"));
  EXPECT_THAT(load_error(with("42")), HasSubstr("summary"));
}

// The prototypes' settings (LearningParams): parsed, and every wrong combination refused.
TEST_F(ScenarioTest, ThePrototypesLearningOptions) {
  const auto learning = [&](const std::string& body) {
    return Scenario::load(write(std::string(kValid) + "learning { " + body + " }\n"))->spec().learning;
  };
  const LearningParams defaults = Scenario::load(write(kValid))->spec().learning;
  EXPECT_EQ(defaults.exploration, LearningParams::Exploration::kExponential);
  EXPECT_EQ(defaults.epsilon, 1.0);
  EXPECT_EQ(defaults.trace_features, LearningParams::TraceFeatures::kAsQ);
  EXPECT_FALSE(defaults.bootstrap_at_terminal);
  EXPECT_FALSE(defaults.bootstrap_at_cap);
  EXPECT_FALSE(defaults.random_greedy_ties);
  const LearningParams p = learning(
      "epsilon = 0.06, epsilon_factor = 0.99, traces = \"accumulating\", trace_features = \"unnormalised\", "
      "bootstrap_at_terminal = true, bootstrap_at_cap = true, greedy_ties = \"random\"");
  EXPECT_EQ(p.exploration, LearningParams::Exploration::kGeometric);
  EXPECT_EQ(p.epsilon, 0.06);
  EXPECT_EQ(p.epsilon_factor, 0.99);
  EXPECT_EQ(p.trace_features, LearningParams::TraceFeatures::kUnnormalised);
  EXPECT_TRUE(p.bootstrap_at_terminal);
  EXPECT_TRUE(p.bootstrap_at_cap);
  EXPECT_TRUE(p.random_greedy_ties);
  EXPECT_EQ(learning("epsilon = 0.5, decay = 5").exploration, LearningParams::Exploration::kExponential);
  const auto error = [&](const std::string& body) {
    return load_error(std::string(kValid) + "learning { " + body + " }\n");
  };
  EXPECT_THAT(error("decay = 5, epsilon_factor = 0.99"), HasSubstr("are two schedules: give one"));
  EXPECT_THAT(error("epsilon_factor = 1.5"), HasSubstr("epsilon_factor must be in (0, 1]"));
  EXPECT_THAT(error("epsilon_factor = 0"), HasSubstr("epsilon_factor must be in (0, 1]"));
  EXPECT_THAT(error("epsilon = -0.1"), HasSubstr("epsilon must be in [0, 1]"));
  EXPECT_THAT(error("epsilon = 0/0"), HasSubstr("'epsilon' must be finite"));
  EXPECT_THAT(error("greedy_ties = \"first\""), HasSubstr("greedy_ties must be \"lowest\" or \"random\""));
  EXPECT_THAT(error("trace_features = \"raw\""), HasSubstr("trace_features must be \"as_q\" or \"unnormalised\""));
  EXPECT_THAT(error("traces = \"true_online\", trace_features = \"unnormalised\""),
              HasSubstr("does not go with traces = \"true_online\""));
  EXPECT_THAT(error("bootstrap_at_cap = 1"), HasSubstr("bootstrap_at_cap"));
  EXPECT_THAT(error("epsilon_factor = \"0.99\""), HasSubstr("epsilon_factor"));
}

// Softmax (the authors' dribbling prototype): its temperature and floor; epsilon-greedy's and
// softmax's parameters never mixed.
TEST_F(ScenarioTest, SoftmaxSelection) {
  const auto learning = [&](const std::string& body) {
    return Scenario::load(write(std::string(kValid) + "learning { " + body + " }\n"))->spec().learning;
  };
  EXPECT_EQ(Scenario::load(write(kValid))->spec().learning.selection, LearningParams::Selection::kEpsilonGreedy);
  const LearningParams p = learning("selection = \"softmax\", temperature = 70, decay = math.log(20) * 6");
  EXPECT_EQ(p.selection, LearningParams::Selection::kSoftmax);
  EXPECT_EQ(p.temperature, 70.0);
  EXPECT_EQ(p.temperature_floor, 1.0);
  EXPECT_NEAR(p.decay, std::log(20.0) * 6, 1e-12);
  EXPECT_EQ(learning("selection = \"softmax\", temperature = 0, temperature_floor = 0.5").temperature_floor, 0.5);
  const auto error = [&](const std::string& body) {
    return load_error(std::string(kValid) + "learning { " + body + " }\n");
  };
  EXPECT_THAT(error("selection = \"boltzmann\""), HasSubstr("selection must be \"epsilon_greedy\" or \"softmax\""));
  EXPECT_THAT(error("selection = \"softmax\""), HasSubstr("temperature"));
  EXPECT_THAT(error("selection = \"softmax\", temperature = 5, epsilon = 0.1"),
              HasSubstr("epsilon is epsilon-greedy's rate; with selection = \"softmax\" give temperature"));
  EXPECT_THAT(error("temperature = 5"), HasSubstr("temperature and temperature_floor are softmax's"));
  EXPECT_THAT(error("selection = \"softmax\", temperature = -1"), HasSubstr("temperature must be a finite number >= 0"));
  EXPECT_THAT(error("selection = \"softmax\", temperature = 1, temperature_floor = 0"),
              HasSubstr("temperature_floor must be a finite number > 0"));
  EXPECT_THAT(error("selection = \"softmax\", temperature = 1/0"), HasSubstr("'temperature' must be finite"));
}

// The dribbling prototype's coordination of the agents' steps (its MAapproach): independent by
// default, frequency-adjusted with softmax only, any other name refused.
TEST_F(ScenarioTest, Coordination) {
  const auto learning = [&](const std::string& body) {
    return Scenario::load(write(std::string(kValid) + "learning { " + body + " }\n"))->spec().learning;
  };
  EXPECT_EQ(Scenario::load(write(kValid))->spec().learning.coordination, LearningParams::Coordination::kIndependent);
  EXPECT_EQ(learning("selection = \"softmax\", temperature = 11, coordination = \"frequency_adjusted\"").coordination,
            LearningParams::Coordination::kFrequencyAdjusted);
  EXPECT_EQ(learning("coordination = \"independent\"").coordination, LearningParams::Coordination::kIndependent);
  const auto error = [&](const std::string& body) {
    return load_error(std::string(kValid) + "learning { " + body + " }\n");
  };
  EXPECT_THAT(error("coordination = \"frequency_adjusted\""),
              HasSubstr("learning: coordination = \"frequency_adjusted\" scales each step by the softmax "
                        "probabilities of the actions taken: give selection = \"softmax\""));
  EXPECT_THAT(error("selection = \"softmax\", temperature = 1, coordination = \"lenient\""),
              HasSubstr("learning: coordination must be \"independent\" or \"frequency_adjusted\""));
  EXPECT_THAT(error("coordination = 1"), HasSubstr("coordination"));
}

// initial_q: 0 by default, any finite number within +-1e9.
TEST_F(ScenarioTest, InitialQ) {
  EXPECT_EQ(Scenario::load(write(kValid))->spec().learning.initial_q, 0.0);
  EXPECT_EQ(Scenario::load(write(std::string(kValid) + "learning { initial_q = -20 }\n"))->spec().learning.initial_q, -20.0);
  const auto error = [&](const std::string& body) {
    return load_error(std::string(kValid) + "learning { " + body + " }\n");
  };
  EXPECT_THAT(error("initial_q = 1e300"), HasSubstr("learning: initial_q must be a finite number within +-1e9"));
  EXPECT_THAT(error("initial_q = 0/0"), HasSubstr("'initial_q' must be finite"));
  EXPECT_THAT(error("initial_q = '-20'"), HasSubstr("initial_q"));
}

// --set SECTION.KEY=VALUE over the script's declarations: checked as the script's own keys,
// typed from their text, part of the hash; a section the script lacks or another one is refused.
TEST_F(ScenarioTest, OverridesSetDeclarationKeysAsTheScriptWould) {
  const std::string path = write(std::string(kValid) + "learning { alpha = 0.1, episodes = 100 }\n"
                                                       "basis { kernel = 'epanechnikov' }\n");
  const auto plain = Scenario::load(path);
  const auto set = Scenario::load(path, {}, {"learning.alpha=0.25", "learning.lambda=0.5", "basis.kernel=cosine",
                                             "scenario.summary=tried", "learning.greedy_ties=random",
                                             "learning.bootstrap_at_cap=true"});
  EXPECT_EQ(set->spec().learning.alpha, 0.25);
  EXPECT_EQ(set->spec().learning.lambda, 0.5);
  EXPECT_EQ(set->spec().learning.episodes, 100);  // the script's own, where not set
  EXPECT_EQ(set->spec().summary, "tried");
  EXPECT_TRUE(set->spec().learning.random_greedy_ties);
  EXPECT_TRUE(set->spec().learning.bootstrap_at_cap);
  EXPECT_EQ(set->spec().basis.kernel, "cosine");
  EXPECT_EQ(plain->spec().basis.kernel, "epanechnikov");
  EXPECT_NE(set->spec().hash, plain->spec().hash);
  EXPECT_EQ(Scenario::load(path, {}, {"learning.alpha=0.25"})->spec().hash,
            Scenario::load(path, {}, {"learning.alpha=0.25"})->spec().hash);
  auto error = [&](const std::vector<std::string>& o, const std::string& file) {
    try {
      Scenario::load(file, {}, o);
    } catch (const ScriptError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(error({"learning.alpha=2"}, path), HasSubstr("alpha must be in (0, 1]"));
  EXPECT_THAT(error({"learning.alphax=0.2"}, path), HasSubstr("learning: unknown key 'alphax'"));
  EXPECT_THAT(error({"learning.alpha=fast"}, path), HasSubstr("alpha"));
  EXPECT_THAT(error({"state.rho=1"}, path), HasSubstr("only the keys of scenario, basis, learning and noise can be set"));
  EXPECT_THAT(error({"alpha=0.2"}, path), HasSubstr("expected SECTION.KEY=VALUE"));
  EXPECT_THAT(error({"learning.=1"}, path), HasSubstr("expected SECTION.KEY=VALUE"));
  EXPECT_THAT(error({"basis.kernel=cosine"}, write(kValid, "nobasis.lua")),
              HasSubstr("--set basis.kernel: the scenario declares no basis { ... } to set it in"));
}

TEST_F(ScenarioTest, MissingDeclarationsAndFunctions) {
  EXPECT_THAT(load_error(replaced("agents {", "local unused = {")), HasSubstr("missing declaration 'agents { ... }'"));
  EXPECT_THAT(load_error(replaced("function reward(obs, event) return -1 end", "")),
              HasSubstr("missing function 'reward'"));
}

}  // namespace
}  // namespace fsrl::trainer
