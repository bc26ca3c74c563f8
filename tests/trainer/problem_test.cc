// The learning problem checks itself (fsrl/learning/problem.h): each range and rule once, with
// the text the Lua declaration shows too; the agents' layout without a Learner.
#include "fsrl/learning/problem.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fsrl/error.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

LearningProblem two_agents() {
  LearningProblem p;
  p.state = {StateDim{"x", "", StateDim::Kind::kContinuous, 0, 1, 5}};
  p.actions = {ActionDim{"vx", "mm/s", {-10, 0, 10}, 0.001, {}}, ActionDim{"vy", "mm/s", {-5, 5}, 0.001, {}}};
  return p;
}

std::string error_of(const LearningProblem& p) {
  try {
    validate(p);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ProblemTest, TheDefaultsAndThePapersSettingAreValid) {
  EXPECT_NO_THROW(validate(LearningParams{}));
  EXPECT_NO_THROW(validate(two_agents()));
}

TEST(ProblemTest, EachParameterOutOfItsRangeIsNamed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    void (*set)(LearningParams&, double);
    double value;
    const char* message;
  };
  const Case cases[] = {
      {[](LearningParams& p, double v) { p.alpha = v; }, 0, "learning: alpha must be in (0, 1]"},
      {[](LearningParams& p, double v) { p.alpha = v; }, 1.5, "learning: alpha must be in (0, 1]"},
      {[](LearningParams& p, double v) { p.alpha = v; }, nan, "learning: alpha must be in (0, 1]"},
      {[](LearningParams& p, double v) { p.gamma = v; }, -0.1, "learning: gamma must be in (0, 1]"},
      {[](LearningParams& p, double v) { p.lambda = v; }, 2, "learning: lambda must be in (0, 1]"},
      {[](LearningParams& p, double v) { p.trace_cutoff = v; }, 1, "learning: trace_cutoff must be in (0, 1)"},
      {[](LearningParams& p, double v) { p.decay = v; }, -1, "learning: decay must be >= 0"},
      {[](LearningParams& p, double v) { p.epsilon = v; }, 1.01, "learning: epsilon must be in [0, 1]"},
      {[](LearningParams& p, double v) { p.epsilon = v; }, nan, "learning: epsilon must be in [0, 1]"},
      {[](LearningParams& p, double v) { p.episodes = static_cast<std::int64_t>(v); }, 0,
       "learning: episodes must be an integer >= 1"},
  };
  for (const Case& c : cases) {
    LearningParams p;
    c.set(p, c.value);
    try {
      validate(p);
      ADD_FAILURE() << "accepted: " << c.message << " (" << c.value << ")";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
  LearningParams geometric;
  geometric.exploration = LearningParams::Exploration::kGeometric;
  geometric.epsilon_factor = 0;
  EXPECT_THROW(validate(geometric), Error);
  geometric.exploration = LearningParams::Exploration::kExponential;  // the factor is unused then
  EXPECT_NO_THROW(validate(geometric));
  LearningParams dutch;
  dutch.traces = LearningParams::Traces::kTrueOnline;
  dutch.trace_features = LearningParams::TraceFeatures::kUnnormalised;
  EXPECT_THROW(validate(dutch), Error);
}

TEST(ProblemTest, TheAgentsRulesAreChecked) {
  LearningProblem p = two_agents();
  p.actions[1].name = "vx";
  EXPECT_EQ(error_of(p), "agents: 'vx' is declared twice");
  p = two_agents();
  p.actions[0].values.clear();
  EXPECT_EQ(error_of(p), "agent 'vx': no action values");
  p = two_agents();
  p.actions[0].values[1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of(p), "agent 'vx': an action value is not finite");
  p = two_agents();
  p.actions[0].values.assign(kMaxActions + 1, 0);
  EXPECT_THAT(error_of(p), HasSubstr("more than the limit of 4096"));
  p = two_agents();
  p.actions.clear();
  EXPECT_EQ(error_of(p), "agents: no action dimension");
  p = two_agents();
  p.joint_actions = {{0, 0}};
  EXPECT_EQ(error_of(p), "agents: joint needs decomposition = \"centralized\"");
  p.centralized = true;
  EXPECT_EQ(error_of(p), "");
  p.joint_actions = {{0, 0}, {1}};
  EXPECT_EQ(error_of(p), "agents: joint[2] must list one value per agent (2)");
  p.joint_actions.clear();
  p.actions[0].values.assign(300, 0);
  p.actions[1].values.assign(300, 0);  // 90,000 joint actions
  EXPECT_THAT(error_of(p), HasSubstr("more than the limit of 65536 joint actions"));
  p = two_agents();
  p.basis.width = 0;
  EXPECT_EQ(error_of(p), "basis: sigma and width must be > 0");
}

TEST(ProblemTest, DecentralizedAgentsAreOnePerDimensionAndCentralizedOneOverTheProduct) {
  LearningProblem p = two_agents();
  auto agents = agent_actions(p);
  ASSERT_EQ(agents.size(), 2u);
  EXPECT_EQ(agents[1].layout.name, "vy");
  EXPECT_EQ(agents[1].layout.num_actions(), 2u);
  double command[2] = {7, 7};
  agents[1].command(1, command);
  EXPECT_EQ(command[0], 7);  // only its own output
  EXPECT_DOUBLE_EQ(command[1], 0.005);
  p.centralized = true;
  agents = agent_actions(p);
  ASSERT_EQ(agents.size(), 1u);
  EXPECT_EQ(agents[0].layout.name, "joint");
  ASSERT_EQ(agents[0].layout.num_actions(), 6u);
  // The first dimension varies slowest: action 3 is (vx 0, vy 5).
  agents[0].command(3, command);
  EXPECT_DOUBLE_EQ(command[0], 0);
  EXPECT_DOUBLE_EQ(command[1], 0.005);
  agents[0].command(4, command);
  EXPECT_DOUBLE_EQ(command[0], 0.01);
  EXPECT_DOUBLE_EQ(command[1], -0.005);
}

}  // namespace
}  // namespace fsrl::trainer
