// The fast path: the ball's analytic glide on the carpet (carpet_motion.h) and the earliest time
// a foot can reach it, so that phases in which nothing can touch the ball are not integrated.
#include <algorithm>
#include <cmath>

#include "world_impl.h"

namespace fsrl::sim {

// Distance from a point (the ball's centre) to a foot's collision box, from the walk engine's
// pose of that foot (sole centre, height and yaw).
double gap_to_foot(const Vec3& c, const FootState& f) {
  const double dx = c[0] - f.pose.x, dy = c[1] - f.pose.y;
  const double cs = std::cos(f.pose.theta), sn = std::sin(f.pose.theta);
  const Vec3 local(cs * dx + sn * dy, -sn * dx + cs * dy, c[2] - (f.z + kFootHalf[2]));
  Vec3 gap;
  for (int i = 0; i < 3; ++i) gap[i] = local[i] - std::clamp(local[i], -kFootHalf[i], kFootHalf[i]);
  return gap.norm();
}

void World::Impl::ball_at(double time, Vec3& position, Vec3& velocity) const {
  if (!glide.on) {
    Vec3 spin;
    integrated_ball(position, velocity, spin);
    return;
  }
  const CarpetMotion::Point p = glide.motion->at(std::max(0.0, time - glide.t0));
  position = glide.p0 + glide.dir * p.distance;
  velocity = glide.dir * p.speed;
}

// Conservative advancement along the analytic paths of the feet and the ball: the gap cannot
// close faster than their speed bounds, so the next look is as far ahead as the gap allows.
double World::Impl::first_reach(double from, double until) const {
  const double speed = foot_speed_bound() + (glide.on ? glide.motion->top_speed() : 0.0);
  for (double t = from;;) {
    Vec3 c, unused;
    ball_at(phase_start + t, c, unused);
    double gap = std::numeric_limits<double>::infinity();
    for (const Foot foot : {Foot::kLeft, Foot::kRight}) {
      gap = std::min(gap, gap_to_foot(c, engine->foot(foot, t)) - ball_radius);
    }
    if (gap < kReachGap) return t;
    if (t >= until || speed <= 0) return -1.0;
    t = std::min(until, t + (gap - kReachGap / 2) / speed);
  }
}

// The quintic blend peaks at 15/8 of its mean rate; the raised-cosine lift at pi h / T.
double World::Impl::foot_speed_bound() const {
  const double T = engine->params().half_step;
  const Foot swing = engine->swing_foot();
  const Pose2 a = engine->foot(swing, 0).pose, b = engine->foot(swing, T).pose;
  const double corner = std::hypot(kFootHalf[0], kFootHalf[1]);
  const double travel = std::hypot(b.x - a.x, b.y - a.y) + corner * std::abs(b.theta - a.theta);
  return (15.0 / 8.0 * travel + M_PI * engine->params().foot_lift) / T;
}

bool World::Impl::try_start_glide(const BallParams& b) {
  Vec3 c, v, om;
  integrated_ball(c, v, om);
  const double now = ball_time();
  const double speed = std::hypot(v[0], v[1]);
  // On the carpet (ringing on it, or in a hop of well under a millimetre) and moving.
  if (!(c[2] < b.radius + 1e-3 && std::abs(v[2]) < 0.1 && speed > 0)) return false;
  const Vec3 dir(v[0] / speed, v[1] / speed, 0);
  // No spin about the line of travel: it would turn the slip sideways (at most 1 mm/s of it).
  if (std::abs(~om * dir) * b.radius > 1e-3) return false;
  const Vec3 axis(-dir[1], dir[0], 0);  // z x dir: the axis of rolling forward
  const CarpetMotion::Ball carpet{b.radius, b.inertia_factor, b.ground_friction_dynamic,
                                  b.rolling_resistance};
  glide.motion = CarpetMotion::plan(carpet, speed, ~om * axis);
  if (!glide.motion) return false;
  glide.on = true;
  glide.t0 = now;
  glide.p0 = Vec3(c[0], c[1], rest_height);
  glide.dir = dir;
  glide.spin_z = om[2];
  // Clear of the feet for the rest of this phase (the feet hold still after the last one)?
  if (first_reach(std::min(phase_length, now - phase_start), phase_length) >= 0) {
    glide.on = false;
  }
  return glide.on;
}

void World::Impl::end_glide(double time) {
  const CarpetMotion::Point p = glide.motion->at(std::max(0.0, time - glide.t0));
  glide.on = false;
  const Vec3 axis(-glide.dir[1], glide.dir[0], 0);
  start_ball(time, glide.p0 + glide.dir * p.distance, glide.dir * p.speed, axis * p.spin + Vec3(0, 0, glide.spin_z));
}

}  // namespace fsrl::sim
