// Training runs (fsrl/trainer/training_run.h): which trial's model becomes model.h5.
#include "fsrl/trainer/training_run.h"

#include <gtest/gtest.h>

#include "fsrl/trainer/environment.h"

namespace fsrl::trainer {
namespace {

// The best trial is ranked by what its environment names: the kick's errors (lower wins), or the
// return (higher wins) when the environment names no score metrics.
TEST(BestTrialTest, RanksByTheEnvironmentsScoreMetrics) {
  Curves c;
  c.columns = {"return", "decisions", "epsilon", "distance_error", "angle_error"};
  // Trial 0: high return, large errors; trial 1: low return, small errors. Ten episodes each.
  c.trials = {std::vector<std::vector<double>>(10, {-10, 5, 0, 0.9, 0.9}),
              std::vector<std::vector<double>>(10, {-50, 5, 0, 0.2, 0.3})};
  c.score_metrics = make_environment("inwalk_kick", 0)->score_metrics();
  EXPECT_EQ(best_trial(c), 1);
  c.score_metrics = make_environment("mountain_car_3d", 0)->score_metrics();
  EXPECT_TRUE(c.score_metrics.empty());
  EXPECT_EQ(best_trial(c), 0);
  // Only the last tenth counts: trial 0's errors drop to 0 in its last episode.
  c.trials[0].back() = {-10, 5, 0, 0, 0};
  c.score_metrics = {"distance_error", "angle_error"};
  EXPECT_EQ(best_trial(c), 0);
}

}  // namespace
}  // namespace fsrl::trainer
