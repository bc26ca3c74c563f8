// A scenario one step at a time (fsrl/run/scenario_stepper.h): the episodes run_episode runs,
// step for step; the same seed, the same starts; actions and calls out of order refused.
#include "fsrl/learning/metrics.h"
#include "fsrl/run/scenario_stepper.h"
#include "fsrl/learning/sarsa.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fsrl/error.h"
#include "scripts.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

// Always the same actions: what a caller of ScenarioStepper::step would do, as a Chooser.
class Fixed : public Chooser {
 public:
  Fixed(const Learner& learner, std::vector<std::int32_t> actions) : learner_(learner), step_(learner.make_step()) {
    step_.actions = std::move(actions);
  }
  void begin(std::span<const double>, std::span<double> command) override { learner_.command(step_, command); }
  void next(std::span<const double>, std::span<const double>, Ending, std::span<double> command) override {
    learner_.command(step_, command);
  }

 private:
  const Learner& learner_;
  Learner::Step step_;
};

TEST(ScenarioStepperTest, StepsThroughTheEpisodesRunEpisodeRuns) {
  ScenarioStepper env(kKick, 21);
  ASSERT_EQ(env.action_counts(), (std::vector<std::size_t>{16, 15, 17}));
  EXPECT_EQ(env.agent_names(), (std::vector<std::string>{"vx", "vy", "vtheta"}));
  ASSERT_EQ(env.state_dims(), 4u);
  // The reference: run_episode with the same fixed actions, from the same start generator.
  auto scenario = Scenario::load(kKick);
  auto world = make_environment(scenario->spec().environment, scenario->spec().environment_options());
  scenario->bind(*world);
  Learner learner(scenario->spec(), BasisPlugin::find(scenario->spec().basis.kernel));
  Rng starts(derive_seed(21, 0));
  const std::vector<std::int64_t> actions = {12, 7, 8};
  for (int episode = 0; episode < 3; ++episode) {
    Fixed chooser(learner, {12, 7, 8});
    const EpisodeResult ref = run_episode(*scenario, *world, chooser, starts, 4);
    env.reset();
    double ret = 0;
    std::int64_t steps = 0;
    for (;;) {
      const auto r = env.step(actions);
      ret += r.reward;
      ++steps;
      if (r.terminated || r.truncated) break;
    }
    EXPECT_EQ(ret, ref.ret) << "episode " << episode;
    EXPECT_EQ(steps, ref.decisions);
    std::vector<double> m(env.metric_names().size()), m_ref(m.size());
    env.metrics(m);
    metrics_of(*world).metrics(m_ref);
    EXPECT_EQ(m, m_ref);
  }
}

std::vector<double> copy(std::span<const double> s) { return {s.begin(), s.end()}; }

TEST(ScenarioStepperTest, TheSameSeedGivesTheSameStarts) {
  ScenarioStepper a(kKick, 5), b(kKick, 99);
  const auto first = copy(a.reset()), second = copy(a.reset());
  EXPECT_NE(first, second);
  EXPECT_EQ(copy(a.reset(5)), first);  // reseeded: the first start again
  EXPECT_EQ(copy(a.reset()), second);
  EXPECT_NE(copy(b.reset()), first);
  EXPECT_EQ(copy(b.reset(5)), first);
}

TEST(ScenarioStepperTest, ActionsAndCallsOutOfOrderAreRefused) {
  ScenarioStepper env(kKick, 1);
  const std::vector<std::int64_t> ok = {0, 0, 0};
  EXPECT_THROW(env.step(ok), UsageError);  // before reset
  env.reset();
  try {
    env.step(std::vector<std::int64_t>{0, 15, 0});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("action 15 of agent 'vy' is not in [0, 15)"));
  }
  try {
    env.step(std::vector<std::int64_t>{0, -1, 0});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("action -1 of agent 'vy'"));
  }
  try {
    env.step(std::vector<std::int64_t>{0, 0});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("2 actions for 3 agents"));
  }
  env.reset();
  ScenarioStepper::StepResult r;
  do r = env.step(ok); while (!r.terminated && !r.truncated);
  EXPECT_THROW(env.step(ok), UsageError);  // after the end
}

}  // namespace
}  // namespace fsrl::trainer
