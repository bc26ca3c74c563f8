// Calibration: the best roll of a straight full-speed kick over timing and offset lies in
// 1.2 to 1.8 m, the paper's task (ball 1.5 m from the goal, the maximum a kick reaches).
#include "fsrl/sim/kick_sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace fsrl::sim {
namespace {

TEST(KickSweepTest, BestStraightKickRollsAboutOneAndAHalfMetres) {
  const auto trials = kick_sweep(WorldParams{}, {0.02, 0.06}, {0.97, 1.0, 1.03});
  double best = 0;
  int touched = 0;
  for (const KickTrial& t : trials) {
    if (!t.touched) continue;
    ++touched;
    best = std::max(best, t.outcome.distance);
    std::printf("offset %.2f m, start %.2f m: touch after %d phases, roll %.3f m, heading %.1f deg\n",
                t.lateral_offset, t.start_distance, t.phases, t.outcome.distance,
                t.outcome.direction * 180 / M_PI);
  }
  EXPECT_EQ(touched, 6);
  EXPECT_GE(best, 1.2);
  EXPECT_LE(best, 1.8);
}

TEST(KickSweepTest, ARealCarpetsRollingResistanceGivesShortKicks) {
  // Control: with B-Human's real-carpet deceleration (0.35 m/s^2) the same kick is far shorter,
  // so the calibration above is what makes the task the paper's.
  WorldParams p;
  p.ball.rolling_resistance = 0.05;
  const auto trials = kick_sweep(p, {0.03}, {1.0});
  ASSERT_TRUE(trials[0].touched);
  EXPECT_LT(trials[0].outcome.distance, 0.7);
}

}  // namespace
}  // namespace fsrl::sim
