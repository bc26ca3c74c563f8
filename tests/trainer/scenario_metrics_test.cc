// Metrics a scenario declares (metrics { metric { ... } } and episode_metrics(obs, event)):
// parsed strictly, checked against the environment's at bind(), every value checked on every
// call, and joined after the environment's in trials, evaluations and the stepper.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "fsrl/learning/metrics.h"
#include "fsrl/run/evaluate.h"
#include "fsrl/run/scenario_stepper.h"
#include "fsrl/run/trial.h"
#include "scenario_fixture.h"
#include "scripts.h"

namespace fsrl::trainer {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing_scenario::kValid;
using testing_scenario::ScenarioTest;

// kValid with metrics: steps (a mean) and close (a rate), counted by the script itself.
const std::string kMetrics = R"(
metrics {
  score = { "steps" }, headline = { "steps", "close", "goal" }, success = "close",
  metric { name = "steps", unit = "decisions" },
  metric { name = "close", summary = "rate" },
}
local steps, close = 0, false
local plain_reset, plain_reward = reset, reward
function reset(rng, world) steps, close = 0, false return plain_reset(rng, world) end
function reward(obs, event)
  steps = steps + 1
  close = close or math.abs(obs.ball.x - obs.robot.x) < 0.5
  return plain_reward(obs, event)
end
function episode_metrics(obs, event) return { steps = steps, close = close } end
)";

TEST_F(ScenarioTest, DeclaredMetricsAreParsed) {
  const auto s = Scenario::load(write(std::string(kValid) + kMetrics));
  const ScenarioSpec& spec = s->spec();
  ASSERT_EQ(spec.metrics.size(), 2u);
  EXPECT_EQ(spec.metrics[0].name, "steps");
  EXPECT_EQ(spec.metrics[0].unit, "decisions");
  EXPECT_EQ(spec.metrics[0].summary, MetricSpec::Summary::kMean);
  EXPECT_EQ(spec.metrics[1].summary, MetricSpec::Summary::kRate);
  EXPECT_EQ(spec.score_metrics, std::vector<std::string>{"steps"});
  EXPECT_EQ(spec.headline_metrics, (std::vector<std::string>{"steps", "close", "goal"}));
  EXPECT_EQ(spec.success_metric, "close");
  ASSERT_NE(s->episode_metrics(), nullptr);
  EXPECT_EQ(Scenario::load(write(kValid))->episode_metrics(), nullptr);
}

TEST_F(ScenarioTest, BadMetricDeclarationsAreRefused) {
  const auto with = [&](const std::string& metrics, const std::string& fn =
                                                         "function episode_metrics(o, e) return { a = 1 } end\n") {
    return load_error(std::string(kValid) + metrics + "\n" + fn);
  };
  EXPECT_THAT(with("metrics { metric { name = 'a', summary = 'median' } }"),
              HasSubstr("metric: summary must be \"mean\" or \"rate\""));
  EXPECT_THAT(with("metrics { metric { name = 'a' }, metric { name = 'a' } }"), HasSubstr("'a' is declared twice"));
  EXPECT_THAT(with("metrics { }"), HasSubstr("metrics lists nothing"));
  EXPECT_THAT(with("metrics { metric { name = 'a b' } }"), HasSubstr("is not a name of the model format"));
  EXPECT_THAT(with("metrics { metric { name = 'a', colour = 1 } }"), HasSubstr("unknown key 'colour'"));
  EXPECT_THAT(with("metrics { 'a' }"), HasSubstr("metrics[1] must be metric { ... }"));
  EXPECT_THAT(with("metrics { metric { name = 'a' } } metrics { metric { name = 'b' } }"),
              HasSubstr("metrics already declared at line"));
  EXPECT_THAT(with("metrics { metric { name = 'a' } }", ""),
              HasSubstr("declares metrics, but there is no function 'episode_metrics' (got nil)"));
  EXPECT_THAT(with("", "function episode_metrics(o, e) return {} end"),
              HasSubstr("episode_metrics is defined, but no metric is declared"));
  EXPECT_THAT(with("metrics { score = { 'a', 7 }, metric { name = 'a' } }"), HasSubstr("score[2] must be a name"));
}

// Names are checked against the environment's when the scenario is bound to it.
TEST_F(ScenarioTest, DeclaredMetricsMustFitTheEnvironment) {
  const auto bind_error = [&](const std::string& metrics) {
    auto s = Scenario::load(write(std::string(kValid) + metrics +
                                  "\nfunction episode_metrics(o, e) return { a = 1, goal = 1 } end\n"));
    KickEnvironment env(0);
    try {
      s->bind(env);
    } catch (const ScriptError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(bind_error("metrics { metric { name = 'goal' } }"),
              HasSubstr("'goal' is a metric of environment 'inwalk_kick' already"));
  EXPECT_THAT(bind_error("metrics { score = { 'b' }, metric { name = 'a' } }"),
              HasSubstr("score names 'b', which is not a metric (a, angle_error, distance_error"));
  EXPECT_THAT(bind_error("metrics { success = 'c', metric { name = 'a' } }"), HasSubstr("success names 'c'"));
  // The environment's own metrics may rank without the scenario adding any.
  EXPECT_EQ(load_error(std::string(kValid) + "metrics { headline = { 'goal' } }"), "");
}

// Every value episode_metrics returns is checked: a table of exactly the declared names, finite
// numbers, booleans (or 0 or 1) for rates.
TEST_F(ScenarioTest, WhatEpisodeMetricsReturnsIsChecked) {
  const auto values_error = [&](const std::string& returned) {
    auto s = Scenario::load(write(std::string(kValid) +
                                  "metrics { metric { name = 'm' }, metric { name = 'r', summary = 'rate' } }\n"
                                  "function episode_metrics(o, e) return " + returned + " end\n"));
    KickEnvironment env(0);
    s->bind(env);
    Rng rng(1);
    s->reset(rng, env);
    s->observe(env);
    const JoinedMetrics joined(metrics_of(env), s->episode_metrics());
    std::vector<double> out(joined.metric_names().size());
    try {
      joined.metrics(out);
    } catch (const ScriptError& e) {
      return std::string(e.what());
    }
    return "ok " + std::to_string(out[out.size() - 2]) + " " + std::to_string(out.back());
  };
  EXPECT_EQ(values_error("{ m = 2.5, r = true }"), "ok 2.500000 1.000000");
  EXPECT_EQ(values_error("{ m = -1, r = 0 }"), "ok -1.000000 0.000000");
  EXPECT_THAT(values_error("7"), HasSubstr("episode_metrics returned a number, expected a table of the metrics (m, r)"));
  EXPECT_THAT(values_error("{ m = 1 }"), HasSubstr("returned a table of 1 entries, expected one per metric (m, r)"));
  EXPECT_THAT(values_error("{ m = 1, r = true, x = 2 }"), HasSubstr("a table of more than 2 entries"));
  EXPECT_THAT(values_error("{ m = 1, x = true }"), HasSubstr("for metric 'r' a nothing, expected a boolean"));
  EXPECT_THAT(values_error("{ m = 0/0, r = true }"), HasSubstr("for metric 'm' NaN, expected a finite number"));
  EXPECT_THAT(values_error("{ m = 1e300, r = true }"), HasSubstr("magnitude at most 1e9"));
  EXPECT_THAT(values_error("{ m = true, r = true }"), HasSubstr("for metric 'm' a boolean, expected a number"));
  EXPECT_THAT(values_error("{ m = 1, r = 0.5 }"), HasSubstr("expected a boolean (or 0 or 1) for a rate"));
  EXPECT_THAT(values_error("{ m = '1', r = true }"), HasSubstr("for metric 'm' a string, expected a number"));
}

// In a trial and an evaluation the scenario's metrics follow the environment's, and its
// ranking replaces the environment's.
TEST_F(ScenarioTest, DeclaredMetricsReachTrialsEvaluationsAndTheStepper) {
  const std::string path = write(std::string(kValid) + kMetrics);
  TrialOptions o;
  o.scenario = path;
  o.seed = 3;
  o.episodes = 4;
  const TrialResult r = run_trial(o);
  ASSERT_TRUE(r.complete);
  KickEnvironment env(0);
  const auto env_names = metrics_of(env).metric_names();
  ASSERT_EQ(r.columns.size(), 3 + env_names.size() + 2);
  EXPECT_EQ(r.columns[r.columns.size() - 2], "steps");
  EXPECT_EQ(r.columns.back(), "close");
  EXPECT_EQ(r.score_metrics, std::vector<std::string>{"steps"});
  EXPECT_EQ(r.success_metric, "close");
  for (const auto& row : r.curve) {
    EXPECT_EQ(row[r.columns.size() - 2], row[1]);  // steps: one reward per decision
    EXPECT_TRUE(row.back() == 0.0 || row.back() == 1.0);
  }
  EvaluationOptions e;
  e.scenario = path;
  e.random_policy = true;
  e.episodes = 3;
  const EvaluationResult ev = evaluate(e);
  EXPECT_EQ(ev.metrics.back(), "close");
  EXPECT_EQ(ev.mean_of("steps"), ev.mean_of("decisions"));
  ScenarioStepper stepper(path, 1);
  EXPECT_EQ(stepper.metric_names().back(), "close");
  EXPECT_EQ(stepper.metric_names().size(), env_names.size() + 2);
}

}  // namespace
}  // namespace fsrl::trainer
