// The authors' kinematic dribbling world (their mov.c and Episode.m, read by hand; written
// anew here): fsrl/environments/point_field.h states the model.
#include "fsrl/environments/point_field.h"

#include <cmath>
#include <cstdio>

#include "fsrl/error.h"
#include "fsrl/sim/world.h"

namespace fsrl::trainer {
namespace {

const bool registered = register_environment("point_field", [](const EnvironmentOptions& options) {
  WorldSettings world("point_field", options);
  PointFieldParams p;
  p.push_radius = world.take("push_radius", p.push_radius, 0.001, 1.0);
  p.friction = world.take("friction", p.friction, 0, 10);
  world.finish();
  return std::make_unique<PointField>(options.decision_period, p);
});

[[noreturn]] void refuse(const char* format, double value) {
  char message[160];
  std::snprintf(message, sizeof message, format, value);
  throw Error(message);
}

void point(RecordWriter& parent, const char* key, double x, double y) {
  RecordWriter& t = parent.child(key);
  t.number("x", x);
  t.number("y", y);
  t.done();
}

}  // namespace

PointField::PointField(double period, const PointFieldParams& params)
    : period_(period == 0 ? kDefaultPeriod : period), params_(params) {
  if (!(period_ > 0 && period_ <= 10)) {
    throw ScriptError("environment 'point_field': decision must be a period in (0, 10] s");
  }
  outputs_ = {{"vx", {{"mm/s", 1e-3}, {"m/s", 1.0}}},
              {"vy", {{"mm/s", 1e-3}, {"m/s", 1.0}}},
              {"vtheta", {{"deg/s", M_PI / 180}, {"rad/s", 1.0}}}};
}

void PointField::describe(RecordWriter& world) const {
  const sim::FieldParams field;
  world.number("field_length", field.length);
  world.number("field_width", field.width);
  world.number("push_radius", params_.push_radius);
  world.number("friction", params_.friction);
  world.number("period", period_);
  world.number("timeout", kTimeLimit);
}

void PointField::reset(RecordReader& start) {
  const auto read_point = [&start](const char* key, bool with_theta, double* theta) {
    RecordReader& t = start.table(key);
    Point p{t.number("x"), t.number("y")};
    if (with_theta) *theta = t.number("theta");
    t.finish();
    return p;
  };
  double theta = 0;
  const Point robot = read_point("robot", true, &theta);
  const Point ball = read_point("ball", false, nullptr);
  const Point target = read_point("target", false, nullptr);
  double limit = kTimeLimit;
  if (start.present("time_limit")) {
    limit = start.number("time_limit");
    if (!(limit > 0 && limit <= kTimeLimit)) refuse("start: time_limit %g must be in (0, 1000] s", limit);
  }
  double direction_sd = 0, speed_sd = 0, seed = 0;
  if (start.present("push_noise")) {
    RecordReader& n = start.table("push_noise");
    direction_sd = n.number("direction");
    speed_sd = n.number("speed");
    seed = n.number("seed");
    n.finish();
    if (!(direction_sd >= 0 && direction_sd <= 90)) refuse("start: push_noise.direction %g must be in [0, 90] deg", direction_sd);
    if (!(speed_sd >= 0 && speed_sd <= 1)) refuse("start: push_noise.speed %g must be in [0, 1] m/s", speed_sd);
    if (!(seed >= 0 && seed <= 0x1.0p53 && seed == std::floor(seed))) {
      refuse("start: push_noise.seed %g must be an integer in [0, 2^53]", seed);
    }
  }
  const sim::FieldParams field;
  if (field.off_carpet(robot.x, robot.y)) throw Error("start: the robot is off the carpet");
  if (field.off_lines(ball.x, ball.y)) throw Error("start: the ball is off the field");
  start.finish();
  robot_ = robot, ball_ = ball, ball_start_ = ball, target_ = target;
  theta_ = theta;
  time_limit_ = limit;
  direction_sd_ = direction_sd * M_PI / 180, speed_sd_ = speed_sd;
  noise_ = Rng(static_cast<std::uint64_t>(seed));
  ball_speed_ = 0;
  ball_direction_ = std::atan2(ball.y - robot.y, ball.x - robot.x);  // Episode.m's first dirb
  command_[0] = command_[1] = command_[2] = 0;
  time_ = 0;
  steps_ = 0;
  touches_ = 0;
  touched_ = ball_at_rest_ = robot_off_ = ball_off_ = timeout_ = false;
}

void PointField::step(std::span<const double> command) {
  const double vx = command[0], vy = command[1], vtheta = command[2], dt = period_;
  // 1. The ball rolls, with their friction law.
  const bool rolling = ball_speed_ > 0;
  ball_.x += std::cos(ball_direction_) * ball_speed_ * dt;
  ball_.y += std::sin(ball_direction_) * ball_speed_ * dt;
  const double v2 = ball_speed_ * ball_speed_ - 2 * params_.friction * ball_speed_ * dt;
  ball_speed_ = v2 > 0 ? std::sqrt(v2) : 0;
  // 2. The robot walks, in its heading at the period's start.
  const double c = std::cos(theta_), s = std::sin(theta_);
  robot_.x += (c * vx - s * vy) * dt;
  robot_.y += (s * vx + c * vy) * dt;
  const double walk_direction = std::atan2(vy, vx) + theta_;
  theta_ += vtheta * dt;
  // 3. The push, from the robot's new place.
  const double dx = ball_.x - robot_.x, dy = ball_.y - robot_.y;
  touched_ = std::hypot(dx, dy) < params_.push_radius;
  if (touched_) {
    const double speed = std::hypot(vx, vy);
    const double z1 = direction_sd_ > 0 ? noise_.normal() : 0;
    const double z2 = speed_sd_ > 0 ? noise_.normal() : 0;
    const double pushed = (10 * speed + speed_sd_ * z2) * std::cos(ball_direction_ - walk_direction) * speed / kSpeedScale;
    ball_direction_ = std::atan2(dy, dx) + direction_sd_ * z1;
    ball_speed_ = pushed > 0 ? pushed : 0;
    ++touches_;
  }
  ball_at_rest_ = rolling && ball_speed_ == 0;
  command_[0] = vx, command_[1] = vy, command_[2] = vtheta;
  time_ = ++steps_ * dt;  // counted, not summed: the limit falls on its step
  const sim::FieldParams field;
  robot_off_ = field.off_carpet(robot_.x, robot_.y);
  ball_off_ = field.off_lines(ball_.x, ball_.y);
  timeout_ = time_ >= time_limit_ - 1e-9;
}

void PointField::observe(RecordWriter& obs) const {
  RecordWriter& r = obs.child("robot");
  r.number("x", robot_.x);
  r.number("y", robot_.y);
  r.number("theta", theta_);
  r.done();
  point(obs, "ball", ball_.x, ball_.y);
  point(obs, "ball_velocity", std::cos(ball_direction_) * ball_speed_, std::sin(ball_direction_) * ball_speed_);
  point(obs, "target", target_.x, target_.y);
  obs.number("time", time_);
  RecordWriter& c = obs.child("command");
  c.number("vx", command_[0]);
  c.number("vy", command_[1]);
  c.number("vtheta", command_[2]);
  c.done();
  obs.number("touches", touches_);
}

void PointField::events(RecordWriter& event) const {
  event.boolean("touched", touched_);
  event.boolean("ball_at_rest", ball_at_rest_);
  event.boolean("robot_off_field", robot_off_);
  event.boolean("ball_off_field", ball_off_);
  event.boolean("timeout", timeout_);
}

void PointField::metrics(std::span<double> out) const {
  out[0] = touches_;
  out[1] = std::hypot(ball_.x - ball_start_.x, ball_.y - ball_start_.y);
  out[2] = time_;
}

}  // namespace fsrl::trainer
