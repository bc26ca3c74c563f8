// The one episode loop (fsrl/learning/episode.h), without Lua: the call order the docs promise,
// and a C++ task that learns the 3-D Mountain Car through it.
#include "fsrl/learning/episode.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numeric>

#include "countdown_environment.h"
#include "fsrl/learning/choosers.h"
#include "fsrl/environments/mountain_car_3d.h"
#include "mountain_car_task.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::ElementsAre;
using testing_env::Countdown;

class CountdownTask final : public Task {
 public:
  explicit CountdownTask(std::vector<std::string>& log) : log_(log) {}
  void reset(Rng&, Environment& env) override {
    log_.push_back("reset");
    Record start;
    start.number("left", 2);
    env.reset(start);
  }
  void observe(const Environment& env) override {
    log_.push_back("observe");
    env.observe(obs_);
  }
  void state(std::span<double> s) override {
    log_.push_back("features");
    s[0] = obs_.get("left");
  }
  double reward(std::span<double> per_agent) override {
    log_.push_back("reward " + std::to_string(per_agent.size()));
    std::fill(per_agent.begin(), per_agent.end(), 10);
    return 10;
  }
  bool terminal() override {
    log_.push_back("terminal");
    return obs_.get("left") <= 0;
  }
  // Logs the chooser's command and hands the world `gain` times it.
  void actuate(std::span<double> command) override {
    log_.push_back("actuate " + std::to_string(static_cast<int>(command[0])));
    command[0] *= gain;
  }
  double gain = 1;

 private:
  std::vector<std::string>& log_;
  Record obs_;
};

// Pushes 1 every time, logging what it is told; it learns with `rewards` agents and wants the
// state at `wanted` endings.
class OneChooser final : public Chooser {
 public:
  explicit OneChooser(std::vector<std::string>& log, std::size_t rewards = 1, Ending wanted = Ending::kNone)
      : log_(log), rewards_(rewards), wanted_(wanted) {}
  std::size_t num_rewards() const override { return rewards_; }
  bool wants_state(Ending e) const override { return e == wanted_; }
  void begin(std::span<const double> s, std::span<double> c) override {
    log_.push_back("begin " + std::to_string(static_cast<int>(s[0])));
    c[0] = 1;
  }
  void next(std::span<const double> r, std::span<const double> s, Ending e, std::span<double> c) override {
    const char* ending = e == Ending::kTerminal ? "terminal" : e == Ending::kStepCap ? "cap" : "";
    log_.push_back(e == Ending::kNone ? "next " + std::to_string(static_cast<int>(s[0]))
                                      : std::string("next ") + ending);
    EXPECT_EQ(r.size(), rewards_);
    for (double v : r) EXPECT_EQ(v, 10);
    EXPECT_EQ(c[0], 1);  // its last command as it chose it, whatever the task actuated
    c[0] = 1;
  }

 private:
  std::vector<std::string>& log_;
  std::size_t rewards_;
  Ending wanted_;
};

TEST(EpisodeTest, CallsTaskEnvironmentAndChooserInTheDocumentedOrder) {
  std::vector<std::string> log;
  Countdown env(log);
  CountdownTask task(log);
  OneChooser chooser(log);
  Rng rng(1);
  std::vector<double> seen;
  EpisodeHooks hooks;
  EpisodeTimes times;
  hooks.times = &times;
  hooks.on_state = [&](std::span<const double> s) { seen.push_back(s[0]); };
  const EpisodeResult r = run_episode(task, env, chooser, rng, 1, hooks);
  EXPECT_EQ(r.decisions, 2);
  EXPECT_EQ(r.ret, 20);
  EXPECT_THAT(log, ElementsAre("reset", "observe", "features", "begin 2", "actuate 1", "step 1", "observe",
                               "reward 1", "terminal", "features", "next 1", "actuate 1", "step 1", "observe",
                               "reward 1", "terminal", "next terminal"));
  EXPECT_THAT(seen, ElementsAre(2, 1));  // every state decided on, not the terminal one
  EXPECT_GE(times.task, 0);
  EXPECT_GT(times.task + times.environment + times.chooser, 0);
}

// The world gets the task's actuated command (actuator noise, Task::actuate); the chooser keeps
// its own.
TEST(EpisodeTest, TheWorldGetsTheActuatedCommand) {
  std::vector<std::string> log;
  Countdown env(log);
  CountdownTask task(log);
  task.gain = 2;
  OneChooser chooser(log);
  Rng rng(1);
  const EpisodeResult r = run_episode(task, env, chooser, rng, 1, {});
  EXPECT_EQ(r.decisions, 1);  // 2 left, one push of 2
  EXPECT_THAT(log, ElementsAre("reset", "observe", "features", "begin 2", "actuate 1", "step 2", "observe",
                               "reward 1", "terminal", "next terminal"));
}

TEST(EpisodeTest, TheEnvironmentCanEndAnEpisode) {
  std::vector<std::string> log;
  Countdown env(log, 1);  // ends after one step, before the task's terminal would
  CountdownTask task(log);
  OneChooser chooser(log);
  Rng rng(1);
  const EpisodeResult r = run_episode(task, env, chooser, rng, 1);
  EXPECT_EQ(r.decisions, 1);
  EXPECT_EQ(log.back(), "next cap");  // the step cap, not the task's terminal
}

TEST(EpisodeTest, FeaturesAtAnEndingOnlyForAChooserThatBootstrapsThere) {
  for (const Ending wanted : {Ending::kTerminal, Ending::kStepCap}) {
    std::vector<std::string> log;
    Countdown env(log, wanted == Ending::kStepCap ? 1 : 100);
    CountdownTask task(log);
    OneChooser chooser(log, 3, wanted);  // three agents, three rewards
    Rng rng(1);
    run_episode(task, env, chooser, rng, 1);
    const auto last = log.end() - 3;
    EXPECT_THAT(std::vector<std::string>(last, log.end()),
                ElementsAre("terminal", "features", wanted == Ending::kTerminal ? "next terminal" : "next cap"));
    EXPECT_EQ(std::count(log.begin(), log.end(), "reward 3"), wanted == Ending::kStepCap ? 1 : 2);
  }
}

// No Lua anywhere: a C++ task, the built-in Mountain Car, Sarsa(lambda) through run_episode.
TEST(EpisodeTest, ACxxTaskLearnsTheMountainCarWithoutLua) {
  auto env = make_environment("mountain_car_3d");
  tasks::MountainCarTask task;
  const LearningProblem problem = tasks::mountain_car_problem("epanechnikov");
  Learner learner(problem, fsrl::test::build_plugin("epanechnikov"));
  Rng start(1), explore(2);
  SarsaChooser chooser(learner, explore);
  const int episodes = 100;
  std::vector<double> steps;
  for (int ep = 0; ep < episodes; ++ep) {
    chooser.set_exploration(exploration_rate(problem.learning, ep, episodes));
    steps.push_back(static_cast<double>(run_episode(task, *env, chooser, start, 4).decisions));
  }
  const double first = std::accumulate(steps.begin(), steps.begin() + 20, 0.0) / 20;
  const double last = std::accumulate(steps.end() - 20, steps.end(), 0.0) / 20;
  EXPECT_LT(last, 0.5 * first) << "no learning: " << first << " -> " << last << " steps";
}

}  // namespace
}  // namespace fsrl::trainer
