// The Simbody world: a resting ball stays at rest, a robot walking into it kicks it with the
// foot that hits it, the same inputs give the same bits, and bad input changes nothing.
#include "fsrl/sim/world.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace fsrl::sim {
namespace {

// The paper's start: goal centre at (0, 0), ball 1.5 m from it, the robot 1 m behind the ball
// facing it (towards -x).
EpisodeStart straight_start(double lateral = 0.0) {
  return {{2.5, lateral, M_PI}, 1.5, 0.0, 0.0, 0.0};
}

TEST(WorldTest, AResetBallRestsWithoutHoppingOrSinking) {
  World world;
  const Observation o0 = world.reset(straight_start());
  Observation o;
  double highest = 0;
  for (int i = 0; i < 40; ++i) {
    o = world.step({0, 0, 0}).observation;
    highest = std::max(highest, o.ball.z);
  }
  EXPECT_NEAR(o.ball.x, 1.5, 1e-6);
  const double radius = world.params().ball.radius;
  EXPECT_LT(highest, radius);              // it never leaves the carpet: no hop
  EXPECT_NEAR(o.ball.z, o0.ball.z, 2e-5);  // and stays within 20 um of its static sag
  EXPECT_LT(std::hypot(o.ball_velocity.x, o.ball_velocity.y), 1e-6);
  EXPECT_NEAR(o.time, 40 * world.params().walk.half_step, 1e-9);
}

TEST(WorldTest, WalkingStraightIntoTheBallKicksIt) {
  World world;
  world.reset(straight_start(0.05));  // the left foot (robot facing -x: left is -y) lines up
  StepResult r;
  int phases = 0;
  for (; phases < 60; ++phases) {
    r = world.step({0.12, 0, 0});
    if (r.events.touched) break;
  }
  ASSERT_TRUE(r.events.touched) << "no touch after " << phases << " phases";
  EXPECT_FALSE(r.events.stepped_on_ball);
  const Outcome out = world.outcome();
  EXPECT_GT(out.distance, 0.05);
  // Kicked towards the goal (-x), roughly straight.
  EXPECT_LT(std::abs(std::remainder(out.direction - M_PI, 2 * M_PI)), 0.6);
  EXPECT_LT(out.rest_position.x, 1.5);
  std::printf("touch after %d phases at t = %.3f s by the %s foot; rolled %.3f m, heading %.1f deg\n",
              phases + 1, r.events.touch_time, r.events.touch_foot == Foot::kLeft ? "left" : "right",
              out.distance, out.direction * 180 / M_PI);
}

// The contact force finds each foot's box from the prescribed motion (yaw only, the box centre)
// rather than from a Simbody body, so that the fast path can integrate the ball alone: those
// boxes must be where Simbody puts the biped's foot bodies, with the fast path and without it.
TEST(WorldTest, TheBallMeetsTheFeetWhereSimbodysFootBodiesAre) {
  for (const bool fast : {true, false}) {
    SCOPED_TRACE(fast ? "fast path" : "full integration");
    WorldParams p;
    p.fast_path = fast;
    World world(p);
    Observation o = world.reset(straight_start(0.3));
    for (int i = 0; i < 12; ++i) {
      const RobotFrames f = world.robot_frames();
      for (const bool left : {true, false}) {
        const Pose2& pose = left ? o.left_foot : o.right_foot;
        const BodyFrame& frame = left ? f.left_foot : f.right_foot;
        EXPECT_NEAR(frame.origin.x, pose.x, 1e-12);
        EXPECT_NEAR(frame.origin.y, pose.y, 1e-12);
        const double c = std::cos(pose.theta), s = std::sin(pose.theta);
        const double yaw_only[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
        for (int k = 0; k < 9; ++k) EXPECT_NEAR(frame.rotation[k], yaw_only[k], 1e-12) << k;
      }
      o = world.step({0.1, 0.03 * (i % 3 - 1), 0.4 * (i % 2 ? 1 : -1)}).observation;
    }
  }
}

TEST(WorldTest, SameInputsGiveTheSameBits) {
  auto run = [] {
    World world;
    world.reset(straight_start(0.03));
    Observation o;
    for (int i = 0; i < 30; ++i) o = world.step({0.12, 0.01 * (i % 3), 0.05}).observation;
    return o;
  };
  const Observation a = run(), b = run();
  EXPECT_EQ(a.ball.x, b.ball.x);
  EXPECT_EQ(a.ball.y, b.ball.y);
  EXPECT_EQ(a.robot.x, b.robot.x);
}

// A reset restarts the integrator from its own state changed in place (no State copy): a world
// that has kicked, glided and rolled before gives the bits of a fresh one, on both paths.
TEST(WorldTest, AReusedWorldGivesTheBitsOfAFreshOne) {
  for (const bool fast : {true, false}) {
    SCOPED_TRACE(fast ? "fast path" : "full integration");
    WorldParams p;
    p.fast_path = fast;
    auto episode = [](World& world, const EpisodeStart& start) {
      std::vector<double> bits;
      const Observation first = world.reset(start);
      bits.insert(bits.end(), {first.time, first.ball.x, first.ball.y, first.ball.z});
      for (int i = 0; i < 40; ++i) {
        const StepResult r = world.step({0.12, 0.01 * (i % 3) - 0.01, 0.02});
        const Observation& o = r.observation;
        bits.insert(bits.end(), {o.time, o.ball.x, o.ball.y, o.ball.z, o.ball_velocity.x,
                                 o.ball_velocity.y, o.robot.x, o.robot.theta});
        if (r.events.touched) {
          const Outcome out = world.outcome();
          bits.insert(bits.end(), {out.distance, out.direction, out.rest_position.x});
          break;
        }
      }
      return bits;
    };
    World used(p);
    const std::vector<double> kicked = episode(used, straight_start(0.04));
    ASSERT_GT(kicked.size(), 8u * 20);
    EXPECT_EQ(kicked.size() % 8, 7u) << "the first episode must end with a kick";
    const std::vector<double> again = episode(used, straight_start(-0.02));
    World fresh(p);
    EXPECT_EQ(again, episode(fresh, straight_start(-0.02)));
  }
}

TEST(WorldTest, BadInputIsRejectedAndChangesNothing) {
  World world;
  EXPECT_THROW(world.step({0.1, 0, 0}), fsrl::UsageError);
  EXPECT_THROW(world.reset({{NAN, 0, 0}, 1.5, 0, 0, 0}), fsrl::Error);
  auto message = [&](const EpisodeStart& s) {
    try {
      world.reset(s);
    } catch (const fsrl::Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message({{20, 0, 0}, 1.5, 0, 0, 0}), "episode start: the robot must stand on the carpet");
  EXPECT_EQ(message({{2.5, 0, 0}, 1.5, 3.5, 0, 0}), "episode start: the ball must lie inside the field lines");
  EXPECT_EQ(message({{2.5, 0, 0}, 2.52, 0.05, 0, 0}),
            "episode start: the ball must not lie under or inside a foot");
  EXPECT_EQ(message({{2.5, 0, 0}, 2.5, 0, 0, 0}), "episode start: the ball must not lie under or inside a foot");
  EXPECT_EQ(message({{2.5, 0, 0}, 2.8, 0, 0, 0}), "accepted");
  world.reset(straight_start());
  const Observation before = world.step({0.05, 0, 0}).observation;
  EXPECT_THROW(world.step({0, NAN, 0}), fsrl::Error);
  const StepResult after = world.step({0.05, 0, 0});
  EXPECT_NEAR(after.observation.time, before.time + world.params().walk.half_step, 1e-9);
  EXPECT_THROW(world.outcome(), fsrl::UsageError);  // nothing touched
}

TEST(WorldTest, LeavingTheFieldIsAnEvent) {
  World world;
  world.reset({{8.9, 0, 0}, 1.5, 0, 0, 0});  // robot near the far end, walking out
  bool off = false;
  for (int i = 0; i < 60 && !off; ++i) off = world.step({0.12, 0, 0}).events.robot_off_field;
  EXPECT_TRUE(off);
}

}  // namespace
}  // namespace fsrl::sim
