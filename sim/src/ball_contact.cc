// The ball's contact wrench against the carpet and the feet, as a function and as a Simbody force;
// it also records the touches.
#include <algorithm>
#include <cmath>

#include "world_impl.h"

namespace fsrl::sim {
namespace {

// Hunt-Crossley normal force k d^1.5 (1 + 1.5 c d'), regularised Stribeck friction, and on the
// carpet a rolling-resistance torque: one contact's share of the ball's wrench.
void contact(const BallParams& p, const Vec3& n, double depth, const Vec3& ball_point_velocity,
             const Vec3& other_velocity, double dissipation, double mu_static, double mu_dynamic,
             Vec3& force, Vec3& torque, const Vec3& w, bool rolling) {
  const Vec3 vrel = ball_point_velocity - other_velocity;
  const double vn = ~vrel * n;
  const double fn = std::max(0.0, p.stiffness * std::pow(depth, 1.5) * (1.0 - 1.5 * dissipation * vn));
  if (fn <= 0) return;
  const Vec3 vt = vrel - vn * n;
  const double slip = vt.norm();
  const double u = slip / p.stribeck_velocity;
  const double mu = mu_dynamic + (mu_static - mu_dynamic) * std::exp(-u * u);
  const double reg = rolling ? p.slip_regularisation : p.foot_slip_regularisation;
  const Vec3 ft = -mu * fn * vt / std::sqrt(slip * slip + reg * reg);
  const Vec3 r = -p.radius * n;  // centre to contact point
  force += fn * n + ft;
  torque += r % ft;
  if (rolling) {
    const Vec3 wh = w - (~w * n) * n;
    const double wn = wh.norm();
    const double spin_reg = p.slip_regularisation / p.radius;
    torque += -p.rolling_resistance * p.radius * fn * wh / std::sqrt(wn * wn + spin_reg * spin_reg);
  }
}

// A foot's box where the walk prescribes it (no roll or pitch, yaw q[2], the box centre
// q[3..5]; its speeds are qdot), so the ball needs no Simbody body of the foot.
void foot(const World::Impl& world, const BallParams& p, double t, Foot which, const Vec3& c,
          const Vec3& v, const Vec3& w, Vec3& force, Vec3& torque) {
  const SegmentMotion& m = world.prescribed(which == Foot::kLeft ? kLeftFoot : kRightFoot, t - world.phase_start);
  const SimTK::Transform X(SimTK::Rotation(m.q[2], SimTK::ZAxis), Vec3(m.q[3], m.q[4], m.q[5]));
  const Vec3 local = ~X * c;  // ball centre in the foot frame (origin: box centre)
  Vec3 closest;
  for (int i = 0; i < 3; ++i) closest[i] = std::clamp(local[i], -kFootHalf[i], kFootHalf[i]);
  const Vec3 d = local - closest;
  const double dist = d.norm();
  if (dist >= p.radius) return;
  // Centre inside the box (a foot came down on the ball): push it out along the box's z.
  const Vec3 n_local = dist > 1e-9 ? d / dist : Vec3(0, 0, -1);
  const Vec3 n = X.R() * n_local;
  const double depth = p.radius - dist;
  const Vec3 foot_point_velocity = Vec3(m.qdot[3], m.qdot[4], m.qdot[5]) + Vec3(0, 0, m.qdot[2]) % (X.R() * closest);
  contact(p, n, depth, v + w % (-p.radius * n), foot_point_velocity, p.foot_dissipation, p.foot_friction,
          p.foot_friction, force, torque, w, false);
  if (t > world.phase_start + world.engine->params().half_step + 1e-9 && !world.ignore_phase_end) {
    return;  // not this phase (only a trial state can get here)
  }
  if (!world.touched || t < world.touch_time) {
    world.touched = true;
    world.touch_time = t;
    world.touch_foot = which;
  }
  if (!world.contact || t < world.contact_time) {
    world.contact = true;
    world.contact_time = t;
    world.contact_foot = which;
  }
  if (n[2] < -0.5) world.stepped_on = true;
}

// The contact wrench as a Simbody force on the biped's ball (the fully integrated world).
class BallContact : public SimTK::Force::Custom::Implementation {
 public:
  BallContact(const World::Impl* world, const Multibody* system, const BallParams& p)
      : world_(world), system_(system), p_(p) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<Vec3>&, SimTK::Vector&) const override {
    const SimTK::MobilizedBody::Free& ball = system_->ball;
    const SimTK::SpatialVec V = ball.getBodyVelocity(s);
    Vec3 force(0), torque(0);
    ball_contact_wrench(*world_, p_, s.getTime(), ball.getBodyOriginLocation(s), V[1], V[0], force, torque);
    ball.applyBodyForce(s, SimTK::SpatialVec(torque, force), body_forces);
  }

  Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  const World::Impl* world_;
  const Multibody* system_;
  BallParams p_;
};

}  // namespace

void ball_contact_wrench(const World::Impl& world, const BallParams& p, double t, const Vec3& c, const Vec3& v,
                         const Vec3& w, Vec3& force, Vec3& torque) {
  const double d_ground = p.radius - c[2];
  if (d_ground > 0) {
    const Vec3 n(0, 0, 1);
    contact(p, n, d_ground, v + w % (-p.radius * n), Vec3(0), p.ground_dissipation, p.ground_friction_static,
            p.ground_friction_dynamic, force, torque, w, true);
  }
  if (!world.ignore_feet) {
    foot(world, p, t, Foot::kLeft, c, v, w, force, torque);
    foot(world, p, t, Foot::kRight, c, v, w, force, torque);
  }
}

SimTK::Force::Custom::Implementation* new_ball_contact(const World::Impl* world,
                                                       const Multibody* system,
                                                       const BallParams& params) {
  return new BallContact(world, system, params);
}

}  // namespace fsrl::sim
