// The fast path's ball: its own equations of motion under gravity and the contact wrench,
// integrated by adaptive Runge-Kutta-Merson (ball_ode.h).
#include "ball_ode.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "fsrl/error.h"
#include "world_impl.h"

namespace fsrl::sim {
namespace {

using Ball = BallOde::Ball;

Ball operator+(const Ball& a, const Ball& b) { return {a.c + b.c, a.v + b.v, a.w + b.w}; }
Ball operator*(double s, const Ball& a) { return {s * a.c, s * a.v, s * a.w}; }

double largest(const Ball& a) {
  double m = 0;
  for (const Vec3* x : {&a.c, &a.v, &a.w}) {
    for (int i = 0; i < 3; ++i) m = std::max(m, std::abs((*x)[i]));
  }
  return m;
}

}  // namespace

BallOde::BallOde(const World::Impl& world, const BallParams& ball, double accuracy)
    : world_(world),
      ball_(ball),
      accuracy_(accuracy),
      inertia_(ball.inertia_factor * ball.mass * ball.radius * ball.radius) {}

void BallOde::restart(double time, const Vec3& c, const Vec3& v, const Vec3& w) {
  t_ = time;
  y_ = {c, v, w};
  step_ = 0;
}

BallOde::Ball BallOde::rate(double t, const Ball& y) const {
  Vec3 force(0), torque(0);
  ball_contact_wrench(world_, ball_, t, y.c, y.v, y.w, force, torque);
  return {y.v, force / ball_.mass + Vec3(0, 0, -kGravity), torque / inertia_};
}

void BallOde::advance_to(double time) {
  while (t_ < time) {
    const double left = time - t_;
    const double wanted = step_ > 0 ? step_ : 1e-3;
    double h = std::min(wanted, left);
    for (;;) {
      // Merson's five stages: a fourth-order step and, from the same stages, its error estimate.
      const Ball k1 = rate(t_, y_);
      const Ball k2 = rate(t_ + h / 3, y_ + (h / 3) * k1);
      const Ball k3 = rate(t_ + h / 3, y_ + (h / 6) * (k1 + k2));
      const Ball k4 = rate(t_ + h / 2, y_ + (h / 8) * (k1 + 3 * k3));
      const Ball k5 = rate(t_ + h, y_ + (h / 2) * (k1 + -3 * k3 + 4 * k4));
      const double err = largest((h / 30) * (2 * k1 + -9 * k3 + 8 * k4 + -1 * k5));
      // The next step from the estimate (order 4), within 0.1 to 5 times this one.
      const double grow = err > 0 ? std::clamp(0.9 * std::pow(accuracy_ / err, 0.25), 0.1, 5.0) : 5.0;
      if (err <= accuracy_) {
        y_ = y_ + (h / 6) * (k1 + 4 * k4 + k5);
        // The last step, shortened to land on `time`, leaves the next one's size as it was.
        const bool shortened = h == left && left < wanted;
        t_ = h == left ? time : t_ + h;
        if (!shortened) step_ = h * grow;
        break;
      }
      h *= grow;
      if (!(h > 1e-12)) {
        throw Error("ball integration stalled at t = " + std::to_string(t_) + " s (error estimate " +
                    std::to_string(err) + ")");
      }
    }
  }
}

}  // namespace fsrl::sim
