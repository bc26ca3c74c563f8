// The one episode loop and its choosers (fsrl/trainer/episode.h, choosers.h), without Lua: the
// call order the docs promise, and a C++ task that learns the 3-D Mountain Car through it.
#include "fsrl/trainer/episode.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numeric>

#include "fsrl/error.h"
#include "fsrl/model_builder.h"
#include "fsrl/trainer/choosers.h"
#include "fsrl/trainer/mountain_car_3d.h"
#include "mountain_car_task.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A world whose position counts down by the command each step; it ends itself at `limit` steps.
class Countdown final : public Environment {
 public:
  explicit Countdown(std::vector<std::string>& log, int limit = 100) : log_(log), limit_(limit) {}
  const std::vector<OutputSpec>& outputs() const override { return outputs_; }
  void describe(RecordWriter&) const override {}
  void reset(RecordReader& start) override {
    left_ = start.number("left");
    steps_ = 0;
  }
  void step(std::span<const double> command) override {
    log_.push_back("step " + std::to_string(static_cast<int>(command[0])));
    left_ -= command[0];
    ++steps_;
  }
  void observe(RecordWriter& obs) const override { obs.number("left", left_); }
  void events(RecordWriter&) const override {}
  bool ended() const override { return steps_ >= limit_; }
  std::vector<std::string> metric_names() const override { return {"left"}; }
  void metrics(std::span<double> out) const override { out[0] = left_; }

 private:
  std::vector<std::string>& log_;
  std::vector<OutputSpec> outputs_ = {{"push", {{"", 1.0}}}};
  double left_ = 0;
  int steps_ = 0, limit_;
};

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
  void features(std::span<double> s) override {
    log_.push_back("features");
    s[0] = obs_.get("left");
  }
  double reward() override {
    log_.push_back("reward");
    return 10;
  }
  bool terminal() override {
    log_.push_back("terminal");
    return obs_.get("left") <= 0;
  }

 private:
  std::vector<std::string>& log_;
  Record obs_;
};

// Pushes 1 every time, logging what it is told.
class OneChooser final : public Chooser {
 public:
  explicit OneChooser(std::vector<std::string>& log) : log_(log) {}
  void begin(std::span<const double> s, std::span<double> c) override {
    log_.push_back("begin " + std::to_string(static_cast<int>(s[0])));
    c[0] = 1;
  }
  void next(double r, std::span<const double> s, bool terminal, std::span<double> c) override {
    log_.push_back(terminal ? "next terminal" : "next " + std::to_string(static_cast<int>(s[0])));
    EXPECT_EQ(r, 10);
    c[0] = 1;
  }

 private:
  std::vector<std::string>& log_;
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
  EXPECT_THAT(log, ElementsAre("reset", "observe", "features", "begin 2", "step 1", "observe", "reward",
                               "terminal", "features", "next 1", "step 1", "observe", "reward", "terminal",
                               "next terminal"));
  EXPECT_THAT(seen, ElementsAre(2, 1));  // every state decided on, not the terminal one
  EXPECT_GE(times.task, 0);
  EXPECT_GT(times.task + times.environment + times.chooser, 0);
}

TEST(EpisodeTest, TheEnvironmentCanEndAnEpisode) {
  std::vector<std::string> log;
  Countdown env(log, 1);  // ends after one step, before the task's terminal would
  CountdownTask task(log);
  OneChooser chooser(log);
  Rng rng(1);
  const EpisodeResult r = run_episode(task, env, chooser, rng, 1);
  EXPECT_EQ(r.decisions, 1);
  EXPECT_EQ(log.back(), "next terminal");
}

TEST(EpisodeTest, RandomChooserDrawsEveryActionDimension) {
  std::vector<ActionDim> actions = {{"a", "", {1, 2, 3}, 1.0}, {"b", "mm", {5, 6}, 1e-3}};
  Rng rng(7), copy(7);
  RandomChooser chooser(actions, rng);
  std::vector<double> command(2), state = {0};
  for (int i = 0; i < 20; ++i) {
    if (i == 0) {
      chooser.begin(state, command);
    } else {
      chooser.next(0, state, false, command);
    }
    EXPECT_EQ(command[0], actions[0].values[copy.below(3)]);
    EXPECT_EQ(command[1], actions[1].values[copy.below(2)] * 1e-3);
  }
  command = {-1, -1};
  chooser.next(0, state, true, command);  // terminal: nothing drawn, nothing written
  EXPECT_THAT(command, ElementsAre(-1, -1));
}

TEST(EpisodeTest, PolicyChooserMapsOutputsByNameAndUnit) {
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
  const auto kick = make_environment("inwalk_kick", 0);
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
  EXPECT_THROW(chooser.next(0, nan_state, false, command), Error);
}

// No Lua anywhere: a C++ task, the built-in Mountain Car, Sarsa(lambda) through run_episode.
TEST(EpisodeTest, ACxxTaskLearnsTheMountainCarWithoutLua) {
  auto env = make_environment("mountain_car_3d", 0);
  tasks::MountainCarTask task;
  Learner learner(tasks::mountain_car_problem("epanechnikov"), fsrl::test::build_plugin("epanechnikov"));
  Rng start(1), explore(2);
  SarsaChooser chooser(learner, explore);
  const int episodes = 100;
  std::vector<double> steps;
  for (int ep = 0; ep < episodes; ++ep) {
    chooser.set_epsilon(std::exp(-15.0 * ep / episodes));
    steps.push_back(static_cast<double>(run_episode(task, *env, chooser, start, 4).decisions));
  }
  const double first = std::accumulate(steps.begin(), steps.begin() + 20, 0.0) / 20;
  const double last = std::accumulate(steps.end() - 20, steps.end(), 0.0) / 20;
  EXPECT_EQ(first, MountainCar3D::kStepLimit);  // nobody reaches the goal at first
  EXPECT_LT(last, 0.9 * first) << "no learning: " << first << " -> " << last << " steps";
}

}  // namespace
}  // namespace fsrl::trainer
