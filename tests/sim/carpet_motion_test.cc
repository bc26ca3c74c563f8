// The closed-form glide of the ball on the carpet.
//
// Invariants: a ball kicked without spin ends its slide at v0 / (1 + f) (5/7 for a solid
// sphere) after (v0^2 - v1^2) / (2 mu g) of sliding; a rolling ball stops after v^2 / (2 a);
// backspin and topspin agree with a fine numerical integration of the same equations; a
// backspin strong enough to halt the ball while it slides is refused.
#include "fsrl/sim/carpet_motion.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fsrl::sim {
namespace {

constexpr CarpetMotion::Ball kBall{0.05, 0.4, 0.4, 0.017};

double sign(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }

// Explicit integration of the piecewise-constant rates with a 1 us step; sticking is detected
// when the slip changes sign, within a step: up to about 10 um of distance over seconds.
CarpetMotion::Point integrate(const CarpetMotion::Ball& b, double v, double w, double until) {
  const double g = b.gravity, r = b.radius, f = b.inertia_factor, dt = 1e-6;
  double s = 0;
  bool rolling = std::abs(v - r * w) < 1e-12;
  const long steps = std::lround(until / dt);
  for (long k = 0; k < steps && v > 0; ++k) {
    double a, wd;
    if (rolling) {
      a = -b.rolling_resistance * g / (1 + f);
      wd = a / r;
    } else {
      const double sg = sign(v - r * w), sw = w != 0 ? sign(w) : sg;
      a = -b.friction * g * sg;
      wd = (b.friction * g * sg - b.rolling_resistance * g * sw) / (f * r);
    }
    const double before = v - r * w;
    s += v * dt + 0.5 * a * dt * dt;
    v += a * dt;
    w += wd * dt;
    if (!rolling && sign(v - r * w) != sign(before)) {
      rolling = true;
      w = v / r;
    }
  }
  return {s, std::max(v, 0.0), v > 0 ? w : 0.0};
}

TEST(CarpetMotionTest, APureSlideEndsAtFiveSeventhsOfTheKickSpeed) {
  CarpetMotion::Ball b = kBall;
  b.rolling_resistance = 1e-12;  // rolls on for ever, almost
  const auto m = CarpetMotion::plan(b, 0.8, 0.0);
  ASSERT_TRUE(m);
  const double v1 = 0.8 / 1.4, slide = (0.8 - v1) / (0.4 * 9.81);
  const CarpetMotion::Point p = m->at(slide);
  EXPECT_NEAR(p.speed, v1, 1e-6);
  EXPECT_NEAR(p.spin, v1 / 0.05, 1e-4);
  EXPECT_NEAR(p.distance, (0.8 * 0.8 - v1 * v1) / (2 * 0.4 * 9.81), 1e-9);
}

TEST(CarpetMotionTest, ARollingBallStopsAfterItsRollingDistance) {
  const auto m = CarpetMotion::plan(kBall, 0.6, 0.6 / 0.05);
  ASSERT_TRUE(m);
  const double a = 0.017 * 9.81 / 1.4;
  EXPECT_NEAR(m->stop_time(), 0.6 / a, 1e-9);
  EXPECT_NEAR(m->at(m->stop_time()).distance, 0.36 / (2 * a), 1e-9);
  EXPECT_EQ(m->at(m->stop_time() + 5).speed, 0);
  EXPECT_NEAR(m->at(m->stop_time() + 5).distance, m->at(m->stop_time()).distance, 1e-12);
  EXPECT_NEAR(m->time_to_speed(0.3), 0.3 / a, 1e-9);
  EXPECT_DOUBLE_EQ(m->top_speed(), 0.6);
}

TEST(CarpetMotionTest, SpinsAgreeWithNumericalIntegration) {
  // No spin, backspin, some forward spin, topspin (faster than rolling).
  for (const double w : {0.0, -6.0, 5.0, 25.0}) {
    SCOPED_TRACE("spin " + std::to_string(w));
    const auto m = CarpetMotion::plan(kBall, 0.8, w);
    ASSERT_TRUE(m);
    for (const double t : {0.01, 0.05, 0.2, 1.0, 3.0}) {
      const CarpetMotion::Point want = integrate(kBall, 0.8, w, t), got = m->at(t);
      EXPECT_NEAR(got.distance, want.distance, 3e-5) << "t " << t;
      EXPECT_NEAR(got.speed, want.speed, 2e-5) << "t " << t;
      EXPECT_NEAR(got.spin, want.spin, 1e-3) << "t " << t;
    }
  }
  EXPECT_GT(CarpetMotion::plan(kBall, 0.8, 25.0)->top_speed(), 0.8);  // topspin speeds it up
}

TEST(CarpetMotionTest, ABackspinThatHaltsTheSlideIsRefused) {
  EXPECT_FALSE(CarpetMotion::plan(kBall, 0.2, -40.0));
  EXPECT_FALSE(CarpetMotion::plan(kBall, 0.0, -1.0));
}

}  // namespace
}  // namespace fsrl::sim
