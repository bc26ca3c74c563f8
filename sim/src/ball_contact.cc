// The ball's contact force against the carpet and the feet; it also records the first touch.
#include <algorithm>
#include <cmath>

#include "world_impl.h"

namespace fsrl::sim {
namespace {

// All contacts of the ball: the carpet (a plane at z = 0) and the two foot boxes. Hunt-Crossley
// normal force k d^1.5 (1 + 1.5 c d'), regularised Stribeck friction, and on the carpet a
// rolling-resistance torque.
class BallContact : public SimTK::Force::Custom::Implementation {
 public:
  BallContact(const World::Impl* world, const Multibody* system, const BallParams& p)
      : world_(world), system_(system), p_(p) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<Vec3>&, SimTK::Vector&) const override {
    const SimTK::MobilizedBody::Free& ball = system_->ball;
    const Vec3 c = ball.getBodyOriginLocation(s);
    const SimTK::SpatialVec V = ball.getBodyVelocity(s);
    const Vec3 w = V[0], v = V[1];
    Vec3 force(0), torque(0);
    // Carpet.
    const double d_ground = p_.radius - c[2];
    if (d_ground > 0) {
      const Vec3 n(0, 0, 1);
      contact(n, d_ground, v + w % (-p_.radius * n), Vec3(0), p_.ground_dissipation,
              p_.ground_friction_static, p_.ground_friction_dynamic, force, torque, w, true);
    }
    if (!world_->ignore_feet) {
      foot(s, Foot::kLeft, c, v, w, force, torque);
      foot(s, Foot::kRight, c, v, w, force, torque);
    }
    ball.applyBodyForce(s, SimTK::SpatialVec(torque, force), body_forces);
  }

  Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  // A foot's box where the walk prescribes it (its Bushing's q: no roll or pitch, yaw q[2], the
  // box centre q[3..5]; its speeds are qdot), so the ball needs no Simbody body of the foot.
  void foot(const SimTK::State& s, Foot which, const Vec3& c, const Vec3& v, const Vec3& w,
            Vec3& force, Vec3& torque) const {
    const SegmentMotion& m = world_->prescribed(which == Foot::kLeft ? kLeftFoot : kRightFoot,
                                                s.getTime() - world_->phase_start);
    const SimTK::Transform X(SimTK::Rotation(m.q[2], SimTK::ZAxis), Vec3(m.q[3], m.q[4], m.q[5]));
    const Vec3 local = ~X * c;  // ball centre in the foot frame (origin: box centre)
    Vec3 closest;
    for (int i = 0; i < 3; ++i) closest[i] = std::clamp(local[i], -kFootHalf[i], kFootHalf[i]);
    const Vec3 d = local - closest;
    const double dist = d.norm();
    if (dist >= p_.radius) return;
    // Centre inside the box (a foot came down on the ball): push it out along the box's z.
    const Vec3 n_local = dist > 1e-9 ? d / dist : Vec3(0, 0, -1);
    const Vec3 n = X.R() * n_local;
    const double depth = p_.radius - dist;
    const Vec3 foot_point_velocity = Vec3(m.qdot[3], m.qdot[4], m.qdot[5]) +
                                     Vec3(0, 0, m.qdot[2]) % (X.R() * closest);
    contact(n, depth, v + w % (-p_.radius * n), foot_point_velocity, p_.foot_dissipation,
            p_.foot_friction, p_.foot_friction, force, torque, w, false);
    if (s.getTime() > world_->phase_start + world_->engine->params().half_step + 1e-9 &&
        !world_->ignore_phase_end) {
      return;  // not this phase (only a trial state can get here)
    }
    if (!world_->touched || s.getTime() < world_->touch_time) {
      world_->touched = true;
      world_->touch_time = s.getTime();
      world_->touch_foot = which;
    }
    if (!world_->contact || s.getTime() < world_->contact_time) {
      world_->contact = true;
      world_->contact_time = s.getTime();
      world_->contact_foot = which;
    }
    if (n[2] < -0.5) world_->stepped_on = true;
  }

  void contact(const Vec3& n, double depth, const Vec3& ball_point_velocity,
               const Vec3& other_velocity, double dissipation, double mu_static, double mu_dynamic,
               Vec3& force, Vec3& torque, const Vec3& w, bool rolling) const {
    const Vec3 vrel = ball_point_velocity - other_velocity;
    const double vn = ~vrel * n;
    const double fn =
        std::max(0.0, p_.stiffness * std::pow(depth, 1.5) * (1.0 - 1.5 * dissipation * vn));
    if (fn <= 0) return;
    const Vec3 vt = vrel - vn * n;
    const double slip = vt.norm();
    const double u = slip / p_.stribeck_velocity;
    const double mu = mu_dynamic + (mu_static - mu_dynamic) * std::exp(-u * u);
    const double reg = rolling ? p_.slip_regularisation : p_.foot_slip_regularisation;
    const Vec3 ft = -mu * fn * vt / std::sqrt(slip * slip + reg * reg);
    const Vec3 r = -p_.radius * n;  // centre to contact point
    force += fn * n + ft;
    torque += r % ft;
    if (rolling) {
      const Vec3 wh = w - (~w * n) * n;
      const double wn = wh.norm();
      const double spin_reg = p_.slip_regularisation / p_.radius;
      torque +=
          -p_.rolling_resistance * p_.radius * fn * wh / std::sqrt(wn * wn + spin_reg * spin_reg);
    }
  }

  const World::Impl* world_;
  const Multibody* system_;
  BallParams p_;
};

}  // namespace

SimTK::Force::Custom::Implementation* new_ball_contact(const World::Impl* world,
                                                       const Multibody* system,
                                                       const BallParams& params) {
  return new BallContact(world, system, params);
}

}  // namespace fsrl::sim
