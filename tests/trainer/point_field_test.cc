// The authors' kinematic dribbling world (fsrl/environments/point_field.h), through plain
// records: the walk, the ball's friction law, the push law and its noise worked by hand from
// their mov.c's equations; the events; every start it refuses, and a refused start changes
// nothing. No Lua.
#include "fsrl/environments/point_field.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "fsrl/error.h"
#include "field_start.h"

namespace fsrl::trainer {
namespace {

using ::testing::HasSubstr;

struct Start {
  double x = 6, y = 0, theta = M_PI;  // the robot
  double bx = 5, by = 0;              // the ball
  std::optional<double> time_limit = std::nullopt;  // none: their 1,000 s
  bool noise = false;
  double direction = 4, speed = 0.006, seed = 7;
};

void start(PointField& field, const Start& s) {
  Record r("start");
  testing_env::write_field_start(r, {s.x, s.y, s.theta}, {s.bx, s.by}, {-2, 0});
  if (s.time_limit) r.number("time_limit", *s.time_limit);
  if (s.noise) {
    RecordWriter& n = r.child("push_noise");
    n.number("direction", s.direction);
    n.number("speed", s.speed);
    n.number("seed", s.seed);
  }
  field.reset(r);
}

struct Seen {
  double x, y, theta, bx, by, bvx, bvy, time, touches;
  bool touched, at_rest, robot_off, ball_off, timeout;
};

Seen see(const PointField& field) {
  Record obs("obs"), event("event");
  field.observe(obs);
  field.events(event);
  auto& robot = obs.sub("robot");
  auto& ball = obs.sub("ball");
  auto& velocity = obs.sub("ball_velocity");
  return {robot.get("x"), robot.get("y"), robot.get("theta"), ball.get("x"), ball.get("y"),
          velocity.get("x"), velocity.get("y"), obs.get("time"), obs.get("touches"),
          event.get("touched") != 0, event.get("ball_at_rest") != 0, event.get("robot_off_field") != 0,
          event.get("ball_off_field") != 0, event.get("timeout") != 0};
}

void step(PointField& field, double vx, double vy, double vtheta) {
  field.step(std::vector<double>{vx, vy, vtheta});
}

// The robot walks the command exactly over each 0.2 s, in its heading at the period's start.
TEST(PointFieldTest, TheRobotWalksTheCommandExactly) {
  PointField field(0);
  start(field, {.x = 6, .y = 0, .theta = M_PI / 2, .bx = 1, .by = 0});
  step(field, 0.1, 0.02, 0.5);
  Seen s = see(field);
  // Heading +y: ahead is +y, left is -x.
  EXPECT_NEAR(s.x, 6 - 0.02 * 0.2, 1e-15);
  EXPECT_NEAR(s.y, 0.1 * 0.2, 1e-15);
  EXPECT_NEAR(s.theta, M_PI / 2 + 0.1, 1e-15);
  EXPECT_NEAR(s.time, 0.2, 1e-15);
  step(field, 0.1, 0, 0);
  s = see(field);
  EXPECT_NEAR(s.x, 6 - 0.004 + std::cos(M_PI / 2 + 0.1) * 0.02, 1e-15);
  EXPECT_NEAR(s.y, 0.02 + std::sin(M_PI / 2 + 0.1) * 0.02, 1e-15);
  EXPECT_FALSE(s.touched);
  // Another period.
  PointField slow(0.5);
  start(slow, {.x = 6, .y = 0, .theta = 0, .bx = 1, .by = 0});
  step(slow, 0.1, 0, 0);
  EXPECT_NEAR(see(slow).x, 6.05, 1e-15);
  EXPECT_NEAR(see(slow).time, 0.5, 1e-15);
}

// A push by hand: the robot 45 mm behind the ball walks 20 mm to within 25 mm of it; the ball
// goes off along the robot-to-ball line at (10 s) cos(0) s / 0.1 = 1 m/s for s = 0.1 m/s, then
// rolls with their friction law, v' = sqrt(v^2 - 2 F v dt), until it rests.
TEST(PointFieldTest, APushAndTheRollByHand) {
  PointField field(0);
  start(field, {.x = 1, .y = 0, .theta = 0, .bx = 1.045, .by = 0});
  step(field, 0.1, 0, 0);
  Seen s = see(field);
  EXPECT_TRUE(s.touched);
  EXPECT_EQ(s.touches, 1);
  EXPECT_NEAR(s.bx, 1.045, 1e-15);  // pushed, not yet moved
  EXPECT_NEAR(s.bvx, 1.0, 1e-15);
  EXPECT_NEAR(s.bvy, 0, 1e-15);
  double x = 1.045, v = 1.0;
  int steps = 0;
  bool rested = false;
  while (!rested && steps < 200) {
    step(field, 0, 0, 0);  // the robot stands; the ball rolls away
    ++steps;
    x += v * 0.2;
    const double v2 = v * v - 2 * 0.15 * v * 0.2;
    v = v2 > 0 ? std::sqrt(v2) : 0;
    s = see(field);
    ASSERT_NEAR(s.bx, x, 1e-12) << "step " << steps;
    ASSERT_NEAR(s.bvx, v, 1e-12) << "step " << steps;
    EXPECT_FALSE(s.touched);
    rested = s.at_rest;
    EXPECT_EQ(rested, v == 0) << "step " << steps;
  }
  EXPECT_TRUE(rested);
  EXPECT_GT(steps, 20);  // about v / (F dt) = 33 periods
  double m[3];
  field.metrics(m);
  EXPECT_EQ(m[0], 1);                 // touches
  EXPECT_NEAR(m[1], x - 1.045, 1e-12);  // ball_travel
  EXPECT_NEAR(m[2], 0.2 * (steps + 1), 1e-9);
}

// Their push law weighs the walk's direction in the field against the ball's direction before
// the push (at the start, the bearing from the robot), and the walk's speed twice.
TEST(PointFieldTest, ThePushLawWeighsTheWalksDirectionAndSpeed) {
  PointField field(0);
  // Half speed to the left, along the ball's bearing (+90 degrees): (10 x 0.05) x 1 x 0.05 / 0.1,
  // a quarter of the full-speed push.
  start(field, {.x = 1, .y = 0, .theta = 0, .bx = 1, .by = 0.035});
  step(field, 0, 0.05, 0);  // 10 mm to the left: 25 mm from the ball
  Seen s = see(field);
  EXPECT_TRUE(s.touched);
  EXPECT_NEAR(s.bvy, 0.25, 1e-15);
  EXPECT_NEAR(s.bvx, 0, 1e-15);
  // At 60 degrees to a ball bearing 18.4 degrees: the speed times cos(18.4 - 60 degrees), the
  // direction the line from the robot's new place to the ball.
  start(field, {.x = 1, .y = 0, .theta = 0, .bx = 1.03, .by = 0.01});
  const double w = M_PI / 3;
  step(field, 0.1 * std::cos(w), 0.1 * std::sin(w), 0);
  s = see(field);
  const double rx = 1 + 0.02 * std::cos(w), ry = 0.02 * std::sin(w);
  ASSERT_LT(std::hypot(1.03 - rx, 0.01 - ry), 0.030);
  EXPECT_TRUE(s.touched);
  const double speed = (10 * 0.1) * std::cos(std::atan2(0.01, 0.03) - w) * 0.1 / 0.1;
  const double direction = std::atan2(0.01 - ry, 1.03 - rx);
  EXPECT_NEAR(s.bvx, speed * std::cos(direction), 1e-12);
  EXPECT_NEAR(s.bvy, speed * std::sin(direction), 1e-12);
  // Ahead (0 degrees) into a ball bearing +90 degrees: cos 90 = 0, a touch that leaves it still.
  start(field, {.x = 1, .y = 0, .theta = 0, .bx = 1, .by = 0.028});
  step(field, 0.05, 0, 0);  // to x 1.01: 29.7 mm from the ball
  s = see(field);
  EXPECT_TRUE(s.touched);
  EXPECT_NEAR(std::hypot(s.bvx, s.bvy), 0, 1e-15);  // cos(pi / 2) in doubles: 6e-17
  step(field, 0, 0, 0);
  EXPECT_NEAR(see(field).bx, 1, 1e-15);
  EXPECT_EQ(see(field).bvx, 0);
}

// The push noise: a seed gives the same pushes; the direction's spread is the declared one.
TEST(PointFieldTest, PushNoiseIsSeededAndHasTheDeclaredSpread) {
  PointField field(0);
  const auto direction_after_push = [&field](double seed, double sd_deg, double speed_sd) {
    start(field, {.x = 1, .y = 0, .theta = 0, .bx = 1.045, .by = 0, .noise = true, .direction = sd_deg,
                  .speed = speed_sd, .seed = seed});
    step(field, 0.1, 0, 0);
    const Seen s = see(field);
    EXPECT_TRUE(s.touched);
    return std::pair{std::atan2(s.bvy, s.bvx), std::hypot(s.bvx, s.bvy)};
  };
  EXPECT_EQ(direction_after_push(3, 4, 0.006), direction_after_push(3, 4, 0.006));
  EXPECT_NE(direction_after_push(3, 4, 0.006), direction_after_push(4, 4, 0.006));
  double sum = 0, sum2 = 0, speed_sum2 = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const auto [d, v] = direction_after_push(i, 4, 0.01);
    sum += d * 180 / M_PI;
    sum2 += (d * 180 / M_PI) * (d * 180 / M_PI);
    // The ball's direction before the push is the bearing (0), the walk's 0: v = (10 x 0.1 +
    // 0.01 z) x 1 x 0.1 / 0.1, so v - 1 = 0.01 z.
    speed_sum2 += (v - 1) * (v - 1);
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0, 0.5);        // 4 / sqrt(4000) = 0.06 per standard error
  EXPECT_NEAR(sd, 4, 0.3);
  EXPECT_NEAR(std::sqrt(speed_sum2 / n), 0.01, 0.001);
  // Without push_noise, none.
  start(field, {.x = 1, .y = 0, .theta = 0, .bx = 1.045, .by = 0});
  step(field, 0.1, 0, 0);
  EXPECT_EQ(see(field).bvy, 0);
}

// The field's events: the robot off the carpet, the ball off the lines; the time limit ends the
// episode (ended() and event.timeout).
TEST(PointFieldTest, EventsAndTheTimeLimit) {
  PointField field(0);
  start(field, {.x = 1, .y = 3.6, .theta = M_PI / 2, .bx = 5, .by = 0, .time_limit = 1.0});
  step(field, 0.1, 0, 0);  // to y 3.62
  EXPECT_FALSE(see(field).robot_off);
  step(field, 0.1, 0, 0);
  step(field, 0.1, 0, 0);
  step(field, 0.1, 0, 0);  // 3.68
  EXPECT_FALSE(field.ended());
  step(field, 0.1, 0, 0);  // 3.70 at 1.0 s
  Seen s = see(field);
  EXPECT_TRUE(s.timeout);
  EXPECT_TRUE(field.ended());
  EXPECT_FALSE(s.ball_off);
  step(field, 0.1, 0, 0);
  EXPECT_TRUE(see(field).robot_off);  // 3.72 > 7.4 / 2
  // The ball off the lines: y beyond 3 m.
  start(field, {.x = 1, .y = 2.9, .theta = M_PI / 2, .bx = 1, .by = 2.945});
  step(field, 0.1, 0, 0);  // pushed ahead (+y) at 1 m/s
  step(field, 0, 0, 0);    // rolls 0.2 m: y 3.145
  s = see(field);
  EXPECT_TRUE(s.ball_off);
  EXPECT_FALSE(field.ended());  // the scenario's call
  // Their 1,000 s by default.
  start(field, {.x = 1, .y = 0, .theta = 0, .bx = 5, .by = 0});
  for (int i = 0; i < 4999; ++i) step(field, 0, 0, 0);
  EXPECT_FALSE(field.ended());
  step(field, 0, 0, 0);
  EXPECT_TRUE(field.ended());
}

// Every start it cannot mean is refused, naming what is wrong; the episode before goes on as
// it was.
TEST(PointFieldTest, RefusesStartsItCannotMeanAndKeepsTheEpisode) {
  PointField field(0);
  start(field, {.x = 1, .y = 0, .theta = 0, .bx = 1.045, .by = 0});
  step(field, 0.1, 0, 0);
  const Seen before = see(field);
  const std::pair<Start, const char*> bad[] = {
      {{.x = 10.5}, "the robot is off the carpet"},
      {{.y = -3.8}, "the robot is off the carpet"},
      {{.bx = -0.1}, "the ball is off the field"},
      {{.by = 3.1}, "the ball is off the field"},
      {{.time_limit = 1001}, "time_limit 1001 must be in (0, 1000] s"},
      {{.time_limit = 0}, "time_limit 0 must be in (0, 1000] s"},
      {{.noise = true, .direction = -1}, "push_noise.direction -1 must be in [0, 90] deg"},
      {{.noise = true, .direction = 1e300}, "push_noise.direction 1e+300 must be in [0, 90] deg"},
      {{.noise = true, .speed = 2}, "push_noise.speed 2 must be in [0, 1] m/s"},
      {{.noise = true, .seed = -1}, "push_noise.seed -1 must be an integer in [0, 2^53]"},
      {{.noise = true, .seed = 1.5}, "push_noise.seed 1.5 must be an integer in [0, 2^53]"},
      {{.noise = true, .seed = 1e300}, "must be an integer in [0, 2^53]"},
  };
  for (const auto& [s, message] : bad) {
    SCOPED_TRACE(message);
    EXPECT_THAT([&] { start(field, s); }, ::testing::ThrowsMessage<Error>(HasSubstr(message)));
    const Seen now = see(field);
    EXPECT_EQ(now.x, before.x);
    EXPECT_EQ(now.bvx, before.bvx);
    EXPECT_EQ(now.time, before.time);
    EXPECT_EQ(now.touches, before.touches);
  }
  // Missing, unknown and non-finite keys (the record's own checks).
  Record missing("start");
  missing.child("robot").number("x", 1);
  EXPECT_THAT([&] { field.reset(missing); }, ::testing::ThrowsMessage<ScriptError>(HasSubstr("start.robot.y: missing")));
  Record extra("start");
  RecordWriter& robot = extra.child("robot");
  robot.number("x", 1);
  robot.number("y", 0);
  robot.number("theta", 0);
  robot.number("z", 0);
  EXPECT_THAT([&] { field.reset(extra); }, ::testing::ThrowsMessage<ScriptError>(HasSubstr("z")));
  Record nan("start");
  nan.child("robot").number("x", std::nan(""));
  EXPECT_THROW(field.reset(nan), ScriptError);
  EXPECT_EQ(see(field).x, before.x);
  // A period it cannot keep.
  EXPECT_THAT([] { PointField(-0.1); }, ::testing::ThrowsMessage<ScriptError>(HasSubstr("decision must be a period in (0, 10] s")));
  EXPECT_THROW(PointField(std::nan("")), ScriptError);
  EXPECT_THROW(PointField(1e9), ScriptError);
}

}  // namespace
}  // namespace fsrl::trainer
