// The walk engine does what a B-Human user expects of a velocity command, and its analytic
// derivatives are the derivatives of its poses.
#include "fsrl/sim/walk_engine.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace fsrl::sim {
namespace {

// Average body-frame velocity between two poses reached with one constant twist: the inverse of
// integrate() (SE(2) logarithm), so that a turning robot is measured along its arc.
WalkCommand measured(const Pose2& a, const Pose2& b, double t) {
  const double c = std::cos(a.theta), s = std::sin(a.theta);
  const double dx = c * (b.x - a.x) + s * (b.y - a.y), dy = -s * (b.x - a.x) + c * (b.y - a.y);
  const double th = std::remainder(b.theta - a.theta, 2 * M_PI);
  if (std::abs(th) < 1e-12) return {dx / t, dy / t, 0.0};
  // integrate(): [dx, dy] = (1/w) [[sin, -(1-cos)], [1-cos, sin]] [vx, vy] with w t = th.
  const double w = th / t, sn = std::sin(th), k = 1 - std::cos(th), det = sn * sn + k * k;
  return {w * (sn * dx + k * dy) / det, w * (-k * dx + sn * dy) / det, w};
}

class CommandTest : public testing::TestWithParam<WalkCommand> {};

TEST_P(CommandTest, MeasuredVelocityOverTwentyHalfStepsMatchesTheCommand) {
  const WalkCommand want = GetParam();
  WalkEngine walk(WalkParams{}, {1.0, -2.0, 0.3});
  for (int i = 0; i < 6; ++i) walk.begin_phase(want);  // ramp up (change limit)
  const Pose2 start = walk.body(0.0).pose;
  for (int i = 0; i < 20; ++i) walk.begin_phase(want);
  const double T = walk.params().half_step;
  const WalkCommand got = measured(start, walk.body(0.0).pose, 20 * T);
  const auto near = [](double a, double b, double scale) { return std::abs(a - b) <= 0.05 * scale; };
  EXPECT_TRUE(near(got.vx, want.vx, std::max(std::abs(want.vx), 0.01))) << got.vx;
  EXPECT_TRUE(near(got.vy, want.vy, std::max(std::abs(want.vy), 0.01))) << got.vy;
  EXPECT_TRUE(near(got.vtheta, want.vtheta, std::max(std::abs(want.vtheta), 0.01))) << got.vtheta;
}

INSTANTIATE_TEST_SUITE_P(Commands, CommandTest,
                         testing::Values(WalkCommand{0.12, 0, 0}, WalkCommand{0.06, 0, 0},
                                         WalkCommand{0, 0.05, 0}, WalkCommand{0, -0.03, 0},
                                         WalkCommand{0, 0, 0.5}, WalkCommand{0.1, 0.03, 0.3},
                                         WalkCommand{-0.05, 0.02, -0.2}));

TEST(WalkEngineTest, CommandsAreClippedToTheEngineLimits) {
  WalkEngine walk(WalkParams{});
  WalkCommand c;
  for (int i = 0; i < 5; ++i) c = walk.begin_phase({0.5, 0.07, 0.5236});  // the paper's maxima
  EXPECT_DOUBLE_EQ(c.vx, 0.120);
  EXPECT_DOUBLE_EQ(c.vy, 0.050);  // the paper's 70 mm/s exceeds the engine's 50
  EXPECT_DOUBLE_EQ(c.vtheta, 0.5);
  for (int i = 0; i < 5; ++i) c = walk.begin_phase({-1, -1, -1});
  EXPECT_DOUBLE_EQ(c.vx, -0.080);
}

TEST(WalkEngineTest, ChangesPerPhaseAreLimitedToAThirdOfTheRange) {
  WalkEngine walk(WalkParams{});
  EXPECT_NEAR(walk.begin_phase({0.12, 0, 0}).vx, 0.2 / 3, 1e-12);
  EXPECT_NEAR(walk.begin_phase({0.12, 0, 0}).vx, 0.12, 1e-12);
  EXPECT_NEAR(walk.begin_phase({0.12, 0.05, 0}).vy, 0.1 / 3, 1e-12);
  EXPECT_NEAR(walk.begin_phase({0.12, 0.05, -0.5}).vtheta, -1.0 / 3, 1e-12);
}

TEST(WalkEngineTest, TheCommandIsHeldForTheWholePhase) {
  WalkEngine walk(WalkParams{});
  walk.begin_phase({0.06, 0, 0});
  const FootState a = walk.body(0.01), b = walk.body(0.25);
  EXPECT_NEAR(a.velocity.vx, b.velocity.vx, 1e-15);
  EXPECT_NEAR(a.velocity.vx, 0.06, 1e-12);
}

TEST(WalkEngineTest, FeetAlternateAndTheSupportFootStaysPut) {
  WalkEngine walk(WalkParams{});
  std::vector<int> types;
  for (int i = 0; i < 8; ++i) {
    walk.begin_phase({0.12, 0.0, 0.1});
    types.push_back(walk.phase_type());
    const Foot support = walk.swing_foot() == Foot::kLeft ? Foot::kRight : Foot::kLeft;
    const Pose2 p0 = walk.foot(support, 0).pose, p1 = walk.foot(support, 0.2).pose;
    EXPECT_EQ(p0.x, p1.x);
    EXPECT_EQ(walk.foot(support, 0.1).z, 0.0);
    EXPECT_GT(walk.foot(walk.swing_foot(), walk.params().half_step / 2).z, 0.016);
  }
  EXPECT_THAT(types, testing::ElementsAre(1, 0, 1, 0, 1, 0, 1, 0));
}

TEST(WalkEngineTest, TheLandedFootIsInFrontWhenWalkingForward) {
  WalkEngine walk(WalkParams{});
  for (int i = 0; i < 6; ++i) walk.begin_phase({0.12, 0, 0});
  const double T = walk.params().half_step;
  const Pose2 body = walk.body(T).pose;
  const double swing_x = walk.foot(walk.swing_foot(), T).pose.x - body.x;
  const Foot support = walk.swing_foot() == Foot::kLeft ? Foot::kRight : Foot::kLeft;
  const double support_x = walk.foot(support, T).pose.x - body.x;
  EXPECT_NEAR(swing_x, 0.12 * T / 2, 1e-12);
  EXPECT_NEAR(support_x, -0.12 * T / 2, 1e-12);
}

TEST(WalkEngineTest, PosesAreContinuousAcrossPhases) {
  WalkEngine walk(WalkParams{}, {0, 0, 1.0});
  const double T = walk.params().half_step;
  walk.begin_phase({0.1, 0.02, 0.3});
  for (int i = 0; i < 10; ++i) {
    const FootState body_end = walk.body(T);
    const FootState l = walk.foot(Foot::kLeft, T), r = walk.foot(Foot::kRight, T);
    walk.begin_phase({0.1 - 0.02 * i, 0.02, 0.3 - 0.05 * i});
    EXPECT_NEAR(walk.body(0).pose.x, body_end.pose.x, 1e-12);
    EXPECT_NEAR(walk.body(0).pose.theta, body_end.pose.theta, 1e-12);
    EXPECT_NEAR(walk.foot(Foot::kLeft, 0).pose.x, l.pose.x, 1e-12);
    EXPECT_NEAR(walk.foot(Foot::kRight, 0).pose.y, r.pose.y, 1e-12);
    EXPECT_NEAR(walk.foot(walk.swing_foot(), 0).z, 0.0, 1e-15);
  }
}

TEST(WalkEngineTest, AnalyticDerivativesMatchFiniteDifferences) {
  WalkEngine walk(WalkParams{}, {0.5, 0.5, -0.4});
  walk.begin_phase({0.08, 0.03, 0.4});
  walk.begin_phase({0.12, -0.01, 0.2});
  const double h = 1e-5;
  for (double t = 0.02; t < 0.25; t += 0.03) {
    for (const bool is_body : {true, false}) {
      auto at = [&](double tt) { return is_body ? walk.body(tt) : walk.foot(walk.swing_foot(), tt); };
      const FootState m = at(t - h), c = at(t), p = at(t + h);
      EXPECT_NEAR(c.velocity.vx, (p.pose.x - m.pose.x) / (2 * h), 1e-6);
      EXPECT_NEAR(c.velocity.vy, (p.pose.y - m.pose.y) / (2 * h), 1e-6);
      EXPECT_NEAR(c.velocity.omega, (p.pose.theta - m.pose.theta) / (2 * h), 1e-6);
      EXPECT_NEAR(c.vz, (p.z - m.z) / (2 * h), 1e-6);
      EXPECT_NEAR(c.acceleration.vx, (p.velocity.vx - m.velocity.vx) / (2 * h), 1e-4);
      EXPECT_NEAR(c.acceleration.vy, (p.velocity.vy - m.velocity.vy) / (2 * h), 1e-4);
      EXPECT_NEAR(c.az, (p.vz - m.vz) / (2 * h), 1e-4);
    }
  }
}

TEST(WalkEngineTest, BadInputIsRejectedAndChangesNothing) {
  WalkEngine walk(WalkParams{});
  walk.begin_phase({0.05, 0, 0});
  EXPECT_THROW(walk.begin_phase({NAN, 0, 0}), fsrl::Error);
  EXPECT_THROW(walk.begin_phase({0, INFINITY, 0}), fsrl::Error);
  EXPECT_EQ(walk.phase_index(), 1);
  EXPECT_EQ(walk.command().vx, 0.05);
  WalkParams bad;
  bad.half_step = 0;
  EXPECT_THROW(WalkEngine{bad}, fsrl::Error);
  EXPECT_THROW(WalkEngine(WalkParams{}, {NAN, 0, 0}), fsrl::Error);
}

TEST(WalkEngineTest, SameCommandsGiveTheSameBits) {
  WalkEngine a(WalkParams{}), b(WalkParams{});
  for (int i = 0; i < 50; ++i) {
    const WalkCommand c{0.01 * (i % 13), 0.004 * (i % 7) - 0.01, 0.05 * (i % 5) - 0.1};
    a.begin_phase(c);
    b.begin_phase(c);
  }
  EXPECT_EQ(a.body(0.1).pose.x, b.body(0.1).pose.x);
  EXPECT_EQ(a.foot(Foot::kLeft, 0.13).pose.y, b.foot(Foot::kLeft, 0.13).pose.y);
}

}  // namespace
}  // namespace fsrl::sim
