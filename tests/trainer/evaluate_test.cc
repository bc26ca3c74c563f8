// Evaluation through the runtime (fsrl/trainer/evaluate.h): greedy and seeded, pictures, and a
// model of another state space refused.
#include "fsrl/trainer/evaluate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "fsrl/error.h"
#include "fsrl/model_file.h"
#include "fsrl/trainer/trial.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

TEST(EvaluateTest, RunsTheModelThroughTheRuntime) {
  test::TempDir dir;
  TrialOptions o;
  o.scenario = kKick;
  o.seed = 11;
  o.episodes = 12;
  const TrialResult r = run_trial(o);
  write_model_file(dir.file("m.h5"), r.model);
  EvaluationOptions e;
  e.model = dir.file("m.h5");
  e.scenario = kKick;
  e.episodes = 3;
  e.svg = dir.file("episode.svg");
  const EvaluationResult a = evaluate(e), b = evaluate(e);
  EXPECT_EQ(a.rows, b.rows);  // greedy and seeded: the same episodes
  EXPECT_EQ(a.rows.size(), 3u);
  EXPECT_GT(a.decisions, 3);
  EXPECT_GT(a.decide_ns_median, 0);
  EXPECT_THAT(test::read_file(e.svg), HasSubstr("<svg"));
  // A model of another state space is refused, naming both.
  e.scenario = kScripts + "/inwalk_kick_base.lua";
  try {
    evaluate(e);
    FAIL();
  } catch (const fsrl::Error& err) {
    EXPECT_THAT(err.what(), HasSubstr("its state (rho, gamma, phi, phaseType) is not the scenario's (rho, gamma, phi)"));
  }
  e.random_policy = true;
  e.svg.clear();
  EXPECT_EQ(evaluate(e).rows.size(), 3u);
}

}  // namespace
}  // namespace fsrl::trainer
