#include "fsrl/environments/mountain_car_3d.h"

#include <algorithm>
#include <cmath>
#include "fsrl/error.h"


namespace fsrl::trainer {
namespace {

constexpr double kMinPos = -1.2, kMaxPos = 0.6, kMaxSpeed = 0.07;

void axis(double force, double& p, double& v) {
  v += 0.001 * force - 0.0025 * std::cos(3 * p);
  v *= 0.999;
  v = std::clamp(v, -kMaxSpeed, kMaxSpeed);
  p += v;
  if (p <= kMinPos || p >= kMaxPos) {
    p = std::clamp(p, kMinPos, kMaxPos);
    v = 0;
  }
}

const bool registered = register_environment("mountain_car_3d", [](const EnvironmentOptions& options) {
  if (options.decision_period != 0) {
    throw ScriptError("environment 'mountain_car_3d' decides every step: leave decision out");
  }
  WorldSettings("mountain_car_3d", options).finish();  // it has none
  return std::make_unique<MountainCar3D>();
});

}  // namespace

MountainCar3D::MountainCar3D() { outputs_ = {{"fx", {{"", 1.0}}}, {"fy", {{"", 1.0}}}}; }

void MountainCar3D::describe(RecordWriter& world) const {
  world.number("min_position", kMinPos);
  world.number("max_position", kMaxPos);
  world.number("max_speed", kMaxSpeed);
  world.number("step_limit", kStepLimit);
}

void MountainCar3D::reset(RecordReader& start) {
  const double x = start.number("x"), vx = start.number("vx");
  const double y = start.number("y"), vy = start.number("vy");
  for (const double p : {x, y}) {
    if (p < kMinPos || p > kMaxPos) throw Error("position outside [-1.2, 0.6]");
  }
  for (const double v : {vx, vy}) {
    if (std::abs(v) > kMaxSpeed) throw Error("speed outside [-0.07, 0.07]");
  }
  x_ = x, y_ = y, vx_ = vx, vy_ = vy;
  steps_ = 0;
}

void MountainCar3D::step(std::span<const double> command) {
  double fx = std::clamp(command[0], -1.0, 1.0), fy = std::clamp(command[1], -1.0, 1.0);
  if (fx != 0 && fy != 0) {
    fx *= 0.707;
    fy *= 0.707;
  }
  axis(fx, x_, vx_);
  axis(fy, y_, vy_);
  ++steps_;
}

void MountainCar3D::observe(RecordWriter& obs) const {
  obs.number("x", x_);
  obs.number("y", y_);
  obs.number("vx", vx_);
  obs.number("vy", vy_);
  obs.number("steps", steps_);
  obs.boolean("at_goal", at_goal());
}

void MountainCar3D::events(RecordWriter& event) const {
  event.boolean("goal", at_goal());
  event.boolean("step_limit", steps_ >= kStepLimit);
}

std::vector<std::string> MountainCar3D::metric_names() const { return {"steps", "goal"}; }

void MountainCar3D::metrics(std::span<double> out) const {
  out[0] = steps_;
  out[1] = at_goal() ? 1 : 0;
}

}  // namespace fsrl::trainer
