// The kick's metrics as the paper normalises them (fsrl/environments/kick_metrics.h).
#include "fsrl/environments/kick_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fsrl::trainer {
namespace {

TEST(KickMetricsTest, PaperNormalisations) {
  const sim::Vec3d start{1.5, 0, 0.05};
  sim::Outcome straight;
  straight.touch_position = {1.45, 0, 0.05};
  straight.rest_position = {0.45, 0, 0.05};
  straight.direction = M_PI;
  straight.distance = 1.0;
  KickMetrics m = kick_metrics(start, straight, 0, 0);
  EXPECT_NEAR(m.psi_error, 0.45, 1e-12);
  EXPECT_NEAR(m.distance_error, 0.3, 1e-12);
  EXPECT_NEAR(m.alpha_error, 0, 1e-12);
  EXPECT_FALSE(m.goal);
  // Half the scoring angle off: AngleError 0.5; a ball past the line between the posts scores.
  sim::Outcome goal = straight;
  const double max_angle = std::atan2(0.75, 1.45);
  goal.direction = M_PI + max_angle / 2;
  goal.rest_position = {-0.2, 1.65 * std::tan(max_angle / 2), 0.05};
  m = kick_metrics(start, goal, 0, 0);
  EXPECT_NEAR(m.angle_error, 0.5, 1e-12);
  EXPECT_EQ(m.distance_error, 0);
  EXPECT_TRUE(m.goal);
  // Wide of the post: no goal; far off: AngleError capped at 1.
  goal.rest_position = {-0.2, 0.9, 0.05};
  goal.direction = M_PI / 2;
  m = kick_metrics(start, goal, 0, 0);
  EXPECT_FALSE(m.goal);
  EXPECT_EQ(m.angle_error, 1);
  const KickMetrics none = no_touch_metrics(start, 0, 0);
  EXPECT_EQ(none.distance_error, 1);
  EXPECT_EQ(none.angle_error, 1);
  EXPECT_FALSE(none.touched);
}

}  // namespace
}  // namespace fsrl::trainer
