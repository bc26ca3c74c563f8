#include "fsrl/sim/walk_engine.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "fsrl/error.h"

namespace fsrl::sim {
namespace {

double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

void require_positive(double v, const char* name) {
  if (!std::isfinite(v) || !(v > 0.0)) {
    throw Error(std::string("walk parameter ") + name + " must be positive and finite");
  }
}

// Pose `local` (in the frame of `frame`) expressed in the world. Angles are not wrapped: they
// stay continuous, as prescribed coordinates must.
Pose2 compose(const Pose2& frame, const Pose2& local) {
  const double c = std::cos(frame.theta), s = std::sin(frame.theta);
  return {frame.x + c * local.x - s * local.y, frame.y + s * local.x + c * local.y,
          frame.theta + local.theta};
}

double limit_change(double previous, double wanted, double max_step) {
  return std::clamp(wanted, previous - max_step, previous + max_step);
}

}  // namespace

void WalkParams::validate() const {
  require_positive(half_step, "half_step");
  require_positive(max_forward, "max_forward");
  require_positive(max_backward, "max_backward");
  require_positive(max_side, "max_side");
  require_positive(max_turn, "max_turn");
  require_positive(max_change_fraction, "max_change_fraction");
  require_positive(hip_offset_y, "hip_offset_y");
  if (!std::isfinite(foot_lift) || foot_lift < 0.0) {
    throw Error("walk parameter foot_lift must be finite and not negative");
  }
}

Pose2 integrate(const Pose2& start, const WalkCommand& c, double t) {
  const double w = c.vtheta, wt = w * t;
  double dx, dy;
  if (std::abs(wt) < 1e-9) {
    dx = c.vx * t;
    dy = c.vy * t;
  } else {
    const double s = std::sin(wt), k = 1.0 - std::cos(wt);
    dx = (c.vx * s - c.vy * k) / w;
    dy = (c.vx * k + c.vy * s) / w;
  }
  return compose(start, {dx, dy, wt});
}

WalkEngine::WalkEngine(const WalkParams& params, const Pose2& body) : params_(params), body_start_(body) {
  params_.validate();
  if (!std::isfinite(body.x) || !std::isfinite(body.y) || !std::isfinite(body.theta)) {
    throw Error("walk engine: the start pose must be finite");
  }
  foot_start_[0] = compose(body, {0.0, params_.hip_offset_y, 0.0});
  foot_start_[1] = compose(body, {0.0, -params_.hip_offset_y, 0.0});
  swing_ = Foot::kRight;  // so that the first phase swings the left foot
}

WalkCommand WalkEngine::begin_phase(const WalkCommand& request) {
  if (!std::isfinite(request.vx) || !std::isfinite(request.vy) || !std::isfinite(request.vtheta)) {
    throw Error("walk command must be finite (vx, vy, vtheta)");
  }
  const WalkParams& p = params_;
  WalkCommand next{std::clamp(request.vx, -p.max_backward, p.max_forward),
                   std::clamp(request.vy, -p.max_side, p.max_side),
                   std::clamp(request.vtheta, -p.max_turn, p.max_turn)};
  next.vx = limit_change(command_.vx, next.vx, p.max_change_fraction * (p.max_forward + p.max_backward));
  next.vy = limit_change(command_.vy, next.vy, p.max_change_fraction * 2.0 * p.max_side);
  next.vtheta = limit_change(command_.vtheta, next.vtheta, p.max_change_fraction * 2.0 * p.max_turn);

  // Close the previous phase: the body has moved, the swing foot has landed.
  if (phase_index_ > 0) {
    body_start_ = body_at(p.half_step);
    foot_start_[static_cast<int>(swing_)] = swing_target_;
  }
  swing_ = swing_ == Foot::kLeft ? Foot::kRight : Foot::kLeft;
  command_ = next;
  ++phase_index_;

  // The swing foot lands beside the body's end pose, half a step ahead of it.
  const double T = p.half_step;
  const double side = swing_ == Foot::kLeft ? 1.0 : -1.0;
  swing_target_ = compose(integrate(body_start_, command_, T),
                          {command_.vx * T / 2, side * p.hip_offset_y + command_.vy * T / 2,
                           command_.vtheta * T / 2});
  return command_;
}

int WalkEngine::phase_type() const { return swing_ == Foot::kLeft ? 1 : 0; }

Pose2 WalkEngine::body_at(double t) const { return integrate(body_start_, command_, t); }

FootState WalkEngine::body(double t) const {
  FootState s;
  s.pose = body_at(t);
  const double c = std::cos(s.pose.theta), sn = std::sin(s.pose.theta);
  s.velocity = {c * command_.vx - sn * command_.vy, sn * command_.vx + c * command_.vy, command_.vtheta};
  // A constant body-frame twist: the world velocity turns at the yaw rate.
  s.acceleration = {-command_.vtheta * s.velocity.vy, command_.vtheta * s.velocity.vx, 0.0};
  return s;
}

FootState WalkEngine::foot(Foot which, double t) const {
  FootState s;
  const Pose2& start = foot_start_[static_cast<int>(which)];
  if (which != swing_ || phase_index_ == 0) {
    s.pose = start;  // on the ground, still
    return s;
  }
  const double T = params_.half_step;
  const double u = std::clamp(t / T, 0.0, 1.0);
  // Quintic blend: zero velocity and acceleration at lift-off and touch-down.
  const double blend = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
  const double blend_v = 30.0 * u * u * (1.0 - u) * (1.0 - u) / T;
  const double blend_a = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (T * T);
  const double dx = swing_target_.x - start.x, dy = swing_target_.y - start.y;
  const double dth = wrap_angle(swing_target_.theta - start.theta);
  s.pose = {start.x + blend * dx, start.y + blend * dy, start.theta + blend * dth};
  s.velocity = {blend_v * dx, blend_v * dy, blend_v * dth};
  s.acceleration = {blend_a * dx, blend_a * dy, blend_a * dth};
  // Lift: one raised-cosine arc per phase.
  const double h = params_.foot_lift, w = 2.0 * M_PI / T;
  s.z = 0.5 * h * (1.0 - std::cos(w * u * T));
  s.vz = 0.5 * h * w * std::sin(w * u * T);
  s.az = 0.5 * h * w * w * std::cos(w * u * T);
  return s;
}

}  // namespace fsrl::sim
