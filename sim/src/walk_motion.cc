// The robot's prescribed motion: each body on a Bushing, moved from the walk engine's analytic
// positions, velocities and accelerations.
#include <algorithm>

#include "world_impl.h"

namespace fsrl::sim {
namespace {

// Prescribes a Bushing (q = rotations x, y, z, then translations x, y, z in the ground frame)
// from the walk engine: robot body `which` (RobotBody).
class WalkMotion : public SimTK::Motion::Custom::Implementation {
 public:
  WalkMotion(const World::Impl* world, int which) : world_(world), which_(which) {}
  Implementation* clone() const override { return new WalkMotion(*this); }
  SimTK::Motion::Level getLevel(const SimTK::State&) const override {
    return SimTK::Motion::Position;
  }
  void calcPrescribedPosition(const SimTK::State& s, int nq, Real* q) const override {
    std::copy_n(at(s).q.begin(), nq, q);
  }
  void calcPrescribedPositionDot(const SimTK::State& s, int nq, Real* qd) const override {
    std::copy_n(at(s).qdot.begin(), nq, qd);
  }
  void calcPrescribedPositionDotDot(const SimTK::State& s, int nq, Real* qdd) const override {
    std::copy_n(at(s).qdotdot.begin(), nq, qdd);
  }

 private:
  const SegmentMotion& at(const SimTK::State& s) const {
    return world_->prescribed(which_, s.getTime() - world_->phase_start);
  }
  const World::Impl* world_;
  int which_;
};

}  // namespace

SimTK::Motion::Custom::Implementation* new_walk_motion(const World::Impl* world, int which) {
  return new WalkMotion(world, which);
}

const SegmentMotion& World::Impl::prescribed(int which, double t) const {
  if (!engine) return motions[which];
  const bool leg = which != kTorso && which != kLeftFoot && which != kRightFoot;
  if (t == motions_time && (!leg || legs_time == t)) return motions[which];
  // After the last phase (outcome()) the robot holds still where the phase ended.
  const double T = engine->params().half_step;
  const double at = ignore_phase_end ? T : std::min(t, T);
  FootState body = engine->body(at), left = engine->foot(Foot::kLeft, at),
            right = engine->foot(Foot::kRight, at);
  if (ignore_phase_end) {
    for (FootState* f : {&body, &left, &right}) {
      f->velocity = f->acceleration = {};
      f->vz = f->az = 0;
    }
  }
  auto planar = [](const FootState& f, double height) {
    return SegmentMotion{{0, 0, f.pose.theta, f.pose.x, f.pose.y, f.z + height},
                         {0, 0, f.velocity.omega, f.velocity.vx, f.velocity.vy, f.vz},
                         {0, 0, f.acceleration.omega, f.acceleration.vx, f.acceleration.vy, f.az}};
  };
  motions[kTorso] = planar(body, kTorsoHeight);
  motions[kLeftFoot] = planar(left, kFootHalf[2]);
  motions[kRightFoot] = planar(right, kFootHalf[2]);
  motions_time = t;
  if (!leg) return motions[which];  // the contact force asks for the feet only
  const LegMotion l = leg_motion(body, kTorsoHeight, left, Foot::kLeft);
  const LegMotion r = leg_motion(body, kTorsoHeight, right, Foot::kRight);
  motions[kLeftThigh] = l.thigh;
  motions[kLeftTibia] = l.tibia;
  motions[kRightThigh] = r.thigh;
  motions[kRightTibia] = r.tibia;
  legs_time = t;
  return motions[which];
}

}  // namespace fsrl::sim
