#pragma once
// Internal to fsrl_sim: the fast path's integrated ball. The ball is a homogeneous sphere (the
// inertia I = f m r^2 the same about every axis, so no gyroscopic torque) on which only gravity
// and the contact wrench of ball_contact.cc act; its orientation acts on nothing. Its state is
// then its centre, velocity and spin (9 numbers), integrated here by the same adaptive
// Runge-Kutta-Merson method Simbody integrates the whole world with, at about a hundredth of
// the cost per evaluation (Simbody realizes a multibody system at every stage). The fully
// integrated world (WorldParams::fast_path off) is the reference it is tested against
// (tests/sim/fast_path_test.cc, tests/trainer/dribble_fast_path_test.cc).

#include <Simbody.h>

#include "fsrl/sim/world.h"

namespace fsrl::sim {

class BallOde {
 public:
  /// `accuracy`: the largest error estimate a step may have in any of the 9 numbers, in SI
  /// units (m, m/s, rad/s).
  BallOde(const World::Impl& world, const BallParams& ball, double accuracy);

  /// Puts the ball at `time` with centre `c`, velocity `v` and spin `w` (ground frame).
  void restart(double time, const SimTK::Vec3& c, const SimTK::Vec3& v, const SimTK::Vec3& w);
  /// Integrates to `time` (>= time()), never evaluating the wrench past it.
  /// @throws fsrl::Error if the step size collapses (a non-finite or exploding state).
  void advance_to(double time);

  double time() const { return t_; }
  const SimTK::Vec3& centre() const { return y_.c; }
  const SimTK::Vec3& velocity() const { return y_.v; }
  const SimTK::Vec3& spin() const { return y_.w; }

  /// The ball's 9 numbers, or their rates of change.
  struct Ball {
    SimTK::Vec3 c{0}, v{0}, w{0};  // centre, velocity, spin
  };

 private:
  Ball rate(double t, const Ball& y) const;

  const World::Impl& world_;
  BallParams ball_;
  double accuracy_;
  double inertia_;  // f m r^2, about any axis
  double t_ = 0;
  Ball y_;
  double step_ = 0;  // the next step to try; 0 after a restart
};

}  // namespace fsrl::sim
