// The choosers of the episode loop (fsrl/learning/choosers.h): the random one draws every action
// dimension from its generator; the policy one maps a model's outputs onto an environment's
// commands by name and unit and decides through the runtime; the Sarsa one bootstraps at an
// episode's end where the learning parameters say so.
#include "fsrl/learning/choosers.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "countdown_environment.h"
#include "fsrl/error.h"
#include "fsrl/model_tools/model_builder.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing_env::Countdown;

const std::array<double, 1> kNoReward{0};

TEST(ChoosersTest, RandomChooserDrawsEveryActionDimension) {
  std::vector<ActionDim> actions = {{"a", "", {1, 2, 3}, 1.0, {}}, {"b", "mm", {5, 6}, 1e-3, {}}};
  Rng rng(7), copy(7);
  RandomChooser chooser(actions, rng);
  std::vector<double> command(2), state = {0};
  for (int i = 0; i < 20; ++i) {
    if (i == 0) {
      chooser.begin(state, command);
    } else {
      chooser.next(kNoReward, state, Ending::kNone, command);
    }
    EXPECT_EQ(command[0], actions[0].values[copy.below(3)]);
    EXPECT_EQ(command[1], actions[1].values[copy.below(2)] * 1e-3);
  }
  command = {-1, -1};
  chooser.next(kNoReward, state, Ending::kTerminal, command);  // an ending: nothing drawn, nothing written
  EXPECT_THAT(command, ElementsAre(-1, -1));
}

TEST(ChoosersTest, PolicyChooserMapsOutputsByNameAndUnit) {
  std::vector<std::string> log;
  Countdown env(log);
  Model m = make_paper_model(Decomposition::kDecentralized, "cosine");
  randomise_weights(m, 3, 1.0f);
  add_golden_examples(m, fsrl::test::build_plugin("cosine"), 4, 4);
  const auto policy = Policy::create(m, fsrl::test::build_plugin("cosine"));
  try {
    PolicyChooser chooser(policy, env);
    ADD_FAILURE() << "a kick model was mapped onto a countdown";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("model output 'vx' is not a command of the environment"));
  }
  const auto kick = make_environment("inwalk_kick");
  PolicyChooser chooser(policy, *kick);
  std::vector<double> command(3);
  const std::vector<double> state = {400, 10, -20, 1};
  chooser.begin(state, command);
  Workspace ws(*policy);
  ASSERT_EQ(decide(*policy, state, ws), DecideStatus::kOk);
  EXPECT_DOUBLE_EQ(command[0], policy->action_value(0, static_cast<std::size_t>(ws.actions()[0]), 0) * 1e-3);
  EXPECT_DOUBLE_EQ(command[2], policy->action_value(2, static_cast<std::size_t>(ws.actions()[2]), 0) * M_PI / 180);
  EXPECT_EQ(chooser.latencies_ns().size(), 1u);
  const std::vector<double> nan_state = {NAN, 10, -20, 1};
  EXPECT_THROW(chooser.next(kNoReward, nan_state, Ending::kNone, command), Error);
}

// One agent, one dimension with cores at 0, 1, 2 and a triangular kernel of width 2 spacings (a
// state on a core activates it alone); alpha 0.5, gamma 0.9; Q(core 1, action 0) = 4.
TEST(ChoosersTest, SarsaChooserBootstrapsAtAnEndingWhereAsked) {
  for (const Ending ending : {Ending::kTerminal, Ending::kStepCap}) {
    for (const bool bootstrap : {false, true}) {
      LearningProblem p;
      p.state = {{"x", "", StateDim::Kind::kContinuous, 0, 2, 3}};
      p.basis = {"triangular", 0.5, 2.0, true};
      p.actions = {{"a", "", {0, 1}, 1.0, {}}};
      p.learning.alpha = 0.5;
      p.learning.gamma = 0.9;
      (ending == Ending::kTerminal ? p.learning.bootstrap_at_terminal : p.learning.bootstrap_at_cap) = bootstrap;
      Learner learner(p, fsrl::test::build_plugin("triangular"));
      learner.weights()[1 * learner.row_stride() + 0] = 4.0f;
      Rng explore(1);
      SarsaChooser chooser(learner, explore);  // epsilon 0: greedy, ties to action 0
      EXPECT_EQ(chooser.num_rewards(), 1u);
      EXPECT_EQ(chooser.wants_state(ending), bootstrap);
      EXPECT_FALSE(chooser.wants_state(ending == Ending::kTerminal ? Ending::kStepCap : Ending::kTerminal));
      std::vector<double> command(1, -7);
      chooser.begin(std::vector<double>{0.0}, command);
      EXPECT_EQ(command[0], 0);
      command[0] = -7;
      chooser.next(std::array<double, 1>{-1.0}, std::vector<double>{1.0}, ending, command);
      EXPECT_EQ(command[0], -7);  // an ending: no command
      // delta = -1 + 0.9 * 4 = 2.6 bootstrapped, else -1; w(core 0, action 0) = 0.5 delta.
      EXPECT_FLOAT_EQ(learner.weights()[0], bootstrap ? 1.3f : -0.5f);
    }
  }
}

}  // namespace
}  // namespace fsrl::trainer
