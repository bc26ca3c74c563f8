// The fast path against full integration.
//
// Invariants: over 30 randomised kicks walking straight at full speed (start 0.3 to 0.6 m behind
// the ball, lateral offset up to 6 cm, heading up to 8 degrees off) and 30 with random commands
// (turning, sidestepping, slowing: start 0.3 to 0.5 m from the ball, up to 34 degrees off its
// line, heading up to 29 degrees off), starts that miss the ball drawn again, the fast path (no
// integration of an unreachable resting ball, the closed-form glide on the carpet) and full
// integration touch in the same phase with the same foot, and the ball's rest position differs
// by at most 2 % of the roll distance (2 mm for grazes) and its direction by at most 1 degree
// (for rolls longer than 2 cm); both with the fast path's ball integrated by Simbody (the kick
// world's) and by its own equations (the soccer field's).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "fsrl/sim/world.h"

namespace fsrl::sim {
namespace {

struct Kick {
  bool touched = false;
  int phase = 0;
  Foot foot = Foot::kLeft;
  Outcome outcome;
};

enum Mode { kFull, kFastSimbody, kFastOwn };

Kick kick(const EpisodeStart& start, const std::vector<WalkCommand>& commands, Mode mode) {
  WorldParams p;
  p.fast_path = mode != kFull;
  if (mode == kFastOwn) p.ball_integrator = WorldParams::BallIntegrator::kOwnEquations;
  World world(p);
  world.reset(start);
  Kick k;
  for (std::size_t i = 0; i < commands.size(); ++i) {
    const StepResult r = world.step(commands[i]);
    if (r.events.touched) {
      k = {true, static_cast<int>(i) + 1, r.events.touch_foot, world.outcome()};
      break;
    }
  }
  return k;
}

struct Drawn {
  EpisodeStart start;
  std::vector<WalkCommand> commands;
};

// Compares 30 kicks drawn by `draw` (which gets a uniform sampler), and prints the worst.
void compare_thirty(
    const std::function<Drawn(const std::function<double(double, double)>&)>& draw) {
  std::mt19937_64 rng(2024);
  const auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
  };
  int compared = 0;
  struct Worst {
    double share = 0, angle = 0;  // of the kicks that roll over 10 cm
    double gap = 0;
  } worst[2];
  for (int i = 0; i < 400 && compared < 30; ++i) {
    const Drawn d = draw(uniform);
    const Kick full = kick(d.start, d.commands, kFull);
    for (const Mode mode : {kFastSimbody, kFastOwn}) {
      const Kick fast = kick(d.start, d.commands, mode);
      SCOPED_TRACE("kick " + std::to_string(i) + (mode == kFastOwn ? ", own equations" : ", Simbody"));
      ASSERT_EQ(full.touched, fast.touched);
      if (!full.touched) continue;
      EXPECT_EQ(full.phase, fast.phase);
      EXPECT_EQ(full.foot, fast.foot);
      const double dx = full.outcome.rest_position.x - fast.outcome.rest_position.x;
      const double dy = full.outcome.rest_position.y - fast.outcome.rest_position.y;
      const double angle =
          std::abs(std::remainder(full.outcome.direction - fast.outcome.direction, 2 * M_PI));
      // 2 % of the roll, and 2 mm for a graze that barely moves the ball (a 4 cm nudge differs
      // by 1.05 mm: the friction's 1 cm/s regularisation acts over most of such a roll).
      EXPECT_LE(std::hypot(dx, dy), std::max(0.02 * full.outcome.distance, 2e-3))
          << "roll " << full.outcome.distance;
      if (full.outcome.distance > 0.02) {
        EXPECT_LE(angle, M_PI / 180);
      }
      Worst& w = worst[mode == kFastOwn ? 1 : 0];
      w.gap = std::max(w.gap, std::hypot(dx, dy));
      if (full.outcome.distance > 0.1) {
        w.share = std::max(w.share, std::hypot(dx, dy) / full.outcome.distance);
        w.angle = std::max(w.angle, angle);
      }
    }
    compared += full.touched ? 1 : 0;
  }
  EXPECT_EQ(compared, 30);
  for (int m = 0; m < 2; ++m) {
    std::printf("%s: rest positions within %.1f mm; rolls over 10 cm within %.2f %% of the roll and %.3f deg\n",
                m ? "own equations" : "Simbody", 1e3 * worst[m].gap, 100 * worst[m].share,
                worst[m].angle * 180 / M_PI);
  }
}

TEST(FastPathTest, AgreesWithFullIntegrationOverThirtyStraightKicks) {
  compare_thirty([](const auto& uniform) {
    const double behind = uniform(0.3, 0.6), offset = uniform(-0.06, 0.06);
    return Drawn{{{1.5 + behind, offset, M_PI + uniform(-0.14, 0.14)}, 1.5, 0, 0, 0},
                 std::vector<WalkCommand>(12, WalkCommand{0.12, 0, 0})};
  });
}

TEST(FastPathTest, AgreesWithFullIntegrationOverThirtyKicksTurningAndSidestepping) {
  compare_thirty([](const auto& uniform) {
    const double rho = uniform(0.3, 0.5), phi = uniform(-0.6, 0.6);
    const double x = 1.5 + rho * std::cos(phi), y = rho * std::sin(phi);
    Drawn d{{{x, y, std::atan2(-y, 1.5 - x) + uniform(-0.5, 0.5)}, 1.5, 0, 0, 0}, {}};
    for (int i = 0; i < 12; ++i) {
      d.commands.push_back({uniform(0.0, 0.12), uniform(-0.05, 0.05), uniform(-0.5, 0.5)});
    }
    return d;
  });
}

}  // namespace
}  // namespace fsrl::sim
