// scripts/walk_to_pose.lua, the behaviour written in Lua alone: a brief training learns it
// (held-out starts, through the runtime, against the random policy), with the metrics, the
// ranking and the table columns its file declares.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fsrl/model_file.h"
#include "fsrl/run/evaluate.h"
#include "fsrl/run/trial.h"
#include "scripts.h"
#include "test_util.h"

namespace fsrl::trainer {
namespace {

TEST(WalkToPoseTest, LearnsToReachThePose) {
  test::TempDir dir;
  const std::string scenario = kScripts + "/walk_to_pose.lua";
  TrialOptions o;
  o.scenario = scenario;
  o.seed = 1;
  o.episodes = 2000;
  const TrialResult r = run_trial(o);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.success_metric, "reached");
  EXPECT_EQ(r.score_metrics, std::vector<std::string>{"time_to_pose"});
  EXPECT_EQ(r.headline_metrics, (std::vector<std::string>{"reached", "time_to_pose", "pose_error", "heading_error"}));
  write_model_file(dir.file("m.h5"), r.model);
  EvaluationOptions e;
  e.scenario = scenario;
  e.seed = 7;  // starts the trial never saw
  e.episodes = 50;
  e.model = dir.file("m.h5");
  const double learned = evaluate(e).mean_of("reached");
  e.random_policy = true;
  const double random = evaluate(e).mean_of("reached");
  // Measured on these starts: 0.66 after 2,000 episodes (seed 1), the random policy 0.02; on seed
  // 2027, 0.50 and 0.00.
  EXPECT_GT(learned, 0.4);
  EXPECT_LT(random, 0.1);
}

}  // namespace
}  // namespace fsrl::trainer
